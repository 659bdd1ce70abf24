#!/usr/bin/env python3
"""Run time against error (issue 7): the same impacts in reference mode and in fast modes.

Reference mode is the paper's: nothing skipped, 50 ps, the full 20 us (400,000 steps). The fast
modes are `impact run` options (early stop, a larger step, sleeping grains). For every observable
(V, d, r, Y, U, mean depth of origin, ejecta energy fraction) the script prints the relative
difference of each mode from the reference, with the wall-time ratio and the ratio of
integrated grain-steps (a machine-independent cost).

An impact is chaotic: two reference runs whose projectiles differ by 1e-12 m (a round-off-level
perturbation) end with different craters. The row `perturbed` is such a run; its differences are
the floor below which no fast mode can be judged, and they are what "within x %" must be read
against.

Every run is measured again from its initial.dump and final.dump with this build's
`impact analyze` (so runs made by older builds are measured the same way), in the frame of the
drifting bed (default) or with --frame lab in the fixed frame of physics.md §9 literally.

Runs are kept in --work and reused when their result.json exists (a reference impact at paper
size takes about an hour of one core), so the table can be rebuilt without rerunning:

    cargo build --release
    python3 results/bench/fast_vs_reference.py [--threads 2] [--cases 50:150,10:25] \
        [--modes perturbed,fast,fast-dt100,sleep-fast] > results/bench/fast-vs-reference-DATE.log

Standard library only.
"""

import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# Mode name -> extra `impact run` arguments. The reference is no extra argument.
MODES = {
    "reference": [],
    "perturbed": ["--shift-x", "1e-12"],
    "fast": ["--fast"],
    "fast-dt75": ["--fast", "--dt", "7.5e-11"],
    "fast-dt100": ["--fast", "--dt", "1e-10"],
    # Checks every 0.5 us with a looser kinetic test: the 10-minute setting of issue 7, read off
    # the stop-time/error curve of results/bench/stop_time_error.py (see the README).
    "fast-quick": ["--fast", "--early-stop-options", '{"check_every_s": 5e-7, "bed_kinetic_fraction": 3.5e-3}'],
    "sleep-fast": ["--fast", "--sleep"],
}

OBSERVABLES = [
    ("V", lambda r: r["crater"]["volume_m3"]),
    ("d", lambda r: r["crater"]["depth_m"]),
    ("r", lambda r: r["crater"]["radius_m"]),
    ("Y", lambda r: r["ejecta"]["yield"]),
    ("U", lambda r: r["ejecta"].get("spectrum_u_j")),
    ("z_origin", lambda r: r["ejecta"].get("mean_origin_depth_m")),
    ("E_frac", lambda r: r["ejecta"].get("energy_fraction")),
]


def run_dir(work, np_, v, mode):
    prefix = {"reference": "ref", "perturbed": "refp"}.get(mode, mode)
    return os.path.join(work, f"{prefix}-np{np_}-v{v:g}")


def ensure_run(args, np_, v, mode):
    out = run_dir(args.work, np_, v, mode)
    result = os.path.join(out, "result.json")
    if os.path.exists(result):
        return json.load(open(result)), True
    if args.no_run:
        return None, False
    cmd = [args.impact, "run", "--target", args.target, "--np", str(np_), "--v", str(v), "--out", out,
           "--threads", str(args.threads)] + MODES[mode]
    if os.path.isdir(out):
        cmd.append("--resume")
    print(f"# running: {' '.join(cmd)}", flush=True)
    with open(out + ".log", "a") as log:
        subprocess.run(cmd, check=True, stdout=log, stderr=log)
    return json.load(open(result)), False


def reanalyze(args, np_, v, mode, res):
    """The run's crater and ejecta measured by this build's `impact analyze` in --frame."""
    out = run_dir(args.work, np_, v, mode)
    axis = res["analysis"]["surface"]["impact_xy_m"]
    cmd = [args.impact, "analyze", "--initial", os.path.join(out, "initial.dump"),
           "--final", os.path.join(out, "final.dump"), "--json", "--impact-x", repr(axis[0]),
           "--impact-y", repr(axis[1]), "--impact-energy", repr(res["impact_energy_j"])]
    if args.frame == "lab":
        cmd.append("--lab-frame")
    a = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    return dict(res, crater=a["crater"], ejecta=a["ejecta"], frames=a.get("frames"))


def rel(a, b):
    if a is None or b is None:
        return None
    if b == 0:
        return None if a == 0 else float("inf")
    return (a - b) / abs(b)


def fmt(x):
    return "      -" if x is None else f"{100 * x:+6.2f}%"


def diff(name, a, b):
    """Relative difference, except for the depth of origin: an absolute one in µm (its mean is
    near zero for slow impacts, where a relative difference says nothing)."""
    if name == "z_origin":
        return "      -" if a is None or b is None else f"{(a - b) * 1e6:+6.3f}um"
    return fmt(rel(a, b))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--impact", default=os.path.join(ROOT, "target", "release", "impact"))
    p.add_argument("--target", default=os.path.join(ROOT, "results", "cache", "paper-target-seed1.dump"))
    p.add_argument("--work", default=os.path.join(ROOT, "results", "cache", "fast-vs-ref"))
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--cases", default="50:150,10:25", help="np:v pairs")
    p.add_argument("--modes", default="perturbed,fast,fast-dt100,sleep-fast")
    p.add_argument("--no-run", action="store_true", help="report only the runs that exist; run nothing")
    p.add_argument("--frame", choices=["bed", "lab"], default="bed",
                   help="measure in the frame of the drifting bed (default) or the fixed lab frame")
    args = p.parse_args()
    if not os.path.exists(args.target):
        sys.exit(f"fast_vs_reference: target {args.target} missing; build it with "
                 f"`impact target --side 70.7e-6 --height 70.7e-6 --filling 0.36 --seed 1 --out {args.target}`")
    os.makedirs(args.work, exist_ok=True)
    cases = [(int(c.split(":")[0]), float(c.split(":")[1])) for c in args.cases.split(",")]
    modes = [m for m in args.modes.split(",") if m]
    for m in modes:
        if m not in MODES:
            sys.exit(f"fast_vs_reference: unknown mode {m} (known: {', '.join(MODES)})")
    version = subprocess.run([args.impact, "version"], capture_output=True, text=True).stdout.strip()
    print(f"# fast_vs_reference.py, {time.strftime('%Y-%m-%d %H:%MZ', time.gmtime())}, {version}")
    print(f"# target {os.path.relpath(args.target, ROOT)}; {args.threads} engine threads for the runs this invocation starts; runs in {os.path.relpath(args.work, ROOT)}")
    print(f"# observables measured in the {args.frame} frame by this build's `impact analyze`")
    print("# differences relative to the reference, except z_origin (mean depth of origin): absolute, in um")
    print("# wall = wall-time ratio mode/reference (shared 2-core machine: other runs were going on; see")
    print("#   the absolute wall times; a resumed run reports the wall time of its last part only);")
    print("#   work = ratio of integrated grain-steps (machine-independent)")
    for np_, v in cases:
        ref, reused = ensure_run(args, np_, v, "reference")
        if ref is None:
            print(f"\n## N_p = {np_}, v = {v:g} m/s: reference not run yet")
            continue
        ref = reanalyze(args, np_, v, "reference", ref)
        ref_wall = ref["run"]["wall_s"]
        ref_work = ref["run"]["steps"] * ref["target"]["grains"]
        print(f"\n## N_p = {np_}, v = {v:g} m/s: reference {ref['run']['steps']} steps, wall {ref_wall:.0f} s"
              f"{' (reused)' if reused else ''}")
        vals = "  ".join(f"{name}={fn(ref):.4g}" if fn(ref) is not None else f"{name}=-" for name, fn in OBSERVABLES)
        print(f"#   reference values: {vals}")
        if ref.get("frames"):
            print(f"#   bed drift {[round(x * 1e6, 3) for x in ref['frames']['bed_drift_m']]} um")
        header = "mode          " + " ".join(f"{name:>8}" for name, _ in OBSERVABLES) + "   stop_us   wall_s  wall  work"
        print(header)
        for mode in modes:
            res, _ = ensure_run(args, np_, v, mode)
            if res is None:
                print(f"{mode:13} not run yet")
                continue
            res = reanalyze(args, np_, v, mode, res)
            diffs = " ".join(f"{diff(name, fn(res), fn(ref)):>8}" for name, fn in OBSERVABLES)
            run = res["run"]
            stop_us = run["steps"] * run["dt_s"] * 1e6
            work = run.get("work", {}).get("integrated_grain_steps") or run["steps"] * res["target"]["grains"]
            print(f"{mode:13} {diffs}   {stop_us:7.2f}  {run['wall_s']:7.0f}  {run['wall_s'] / ref_wall:4.2f}  {work / ref_work:4.2f}")
            if run.get("early_stop"):
                print(f"#   {mode}: {run['early_stop']['reason']}")


if __name__ == "__main__":
    main()
