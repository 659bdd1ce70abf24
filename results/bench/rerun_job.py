#!/usr/bin/env python3
"""Runs one finished job of a sweep again with this machine's engine and compares its result.json
with the stored one, field by field: the engine is deterministic (same inputs, same thread count:
bit-identical), so on a new machine — after `sweep import` of the archive and a rebuilt target —
every physics field must come out equal to the last bit. Timings (`run.wall_s`,
`run.phase_times_s`, `run.particle_steps_per_s`) and the target's path are expected to differ, and
fields that only one side has (a newer engine adds some) are listed apart, not counted as
differences.

    python3 results/bench/rerun_job.py results/paper.sqlite <job hash prefix> [--impact-bin B] [--threads N]

The job runs from step 0 with the sweep's checkpoint interval, into a temporary directory, on the
cached target of the database's work tree (`cache/targets/<hash>.dump` next to the database, which
`sweep run` builds). Pick a short job (a snapshot run of 10 000 steps takes about a minute).
Exit status 0 if every shared field is equal, 1 otherwise.
"""
import argparse
import json
import os
import sqlite3
import subprocess
import sys
import tempfile

EXPECTED = ("/run/wall_s", "/run/phase_times_s", "/run/particle_steps_per_s", "/target/path")


def num(x):
    """A number in shortest round-trip text: the engine parses the same double as from the
    orchestrator's text (engine.rs `num`)."""
    return repr(float(x))


def walk(a, b, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            p = f"{path}/{k}"
            if k not in a or k not in b:
                out["one_side"].append(p + (" (stored only)" if k not in b else " (new only)"))
            else:
                walk(a[k], b[k], p, out)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            walk(x, y, f"{path}[{i}]", out)
    elif a != b:
        key = "expected" if path.startswith(EXPECTED) else "differ"
        out[key].append(f"{path}: {str(a)[:50]} → {str(b)[:50]}")
    else:
        out["equal"] += 1


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("db")
    ap.add_argument("job")
    ap.add_argument("--impact-bin", default="target/release/impact")
    ap.add_argument("--threads", default="1")
    a = ap.parse_args()
    con = sqlite3.connect(a.db)
    rows = con.execute(
        "SELECT j.hash, j.params_json, j.target_hash, r.result_json, s.spec_toml FROM jobs j JOIN results r ON r.job_hash = j.hash "
        "JOIN sweep_jobs sj ON sj.job_hash = j.hash JOIN sweeps s ON s.id = sj.sweep_id WHERE j.hash LIKE ?",
        (a.job + "%",),
    ).fetchall()
    if len(rows) != 1:
        sys.exit(f"rerun_job: {len(rows)} finished jobs match {a.job!r}; give a longer prefix")
    job, params_json, target, stored, spec = rows[0]
    p = json.loads(params_json)["params"]
    every = next((l.split("=")[1].strip() for l in spec.splitlines() if l.strip().startswith("checkpoint_every")), "20000")
    dump = os.path.join(os.path.dirname(os.path.abspath(a.db)), "cache", "targets", f"{target}.dump")
    if not os.path.isfile(dump):
        sys.exit(f"rerun_job: no cached target {dump} (run `sweep run` on the study once to build it)")
    out_dir = tempfile.mkdtemp(prefix="rerun-")
    argv = [a.impact_bin, "run", "--target", dump, "--np", str(p["np"]), "--v", num(p["v_m_s"]),
            "--shift-x", num(p["shift_x_m"]), "--shift-y", num(p["shift_y_m"]), "--seed", str(p["seed"]),
            "--steps", str(p["steps"]), "--dt", num(p["dt_s"]), "--out", out_dir, "--checkpoint-every", every] + p["extra_args"]
    print(f"job {job[:12]}: N_p = {p['np']}, v = {p['v_m_s']} m/s, {p['steps']} steps, {a.threads} thread(s)")
    print("  " + " ".join(argv))
    subprocess.run(argv, check=True, env={**os.environ, "RAYON_NUM_THREADS": a.threads}, stderr=subprocess.DEVNULL)
    new = json.load(open(os.path.join(out_dir, "result.json")))
    out = {"equal": 0, "differ": [], "expected": [], "one_side": []}
    walk(json.loads(stored), new, "", out)
    print(f"  {out['equal']} leaf values equal, {len(out['differ'])} differ; "
          f"{len(out['expected'])} expected to differ (timings, path); {len(out['one_side'])} on one side only")
    for what in ("differ", "expected", "one_side"):
        for line in out[what]:
            print(f"  {what}: {line}")
    sys.exit(1 if out["differ"] else 0)


if __name__ == "__main__":
    main()
