#!/usr/bin/env python3
"""The two readings of the paper's sliding limit (Eq. 3, physics.md §11 #4) on grid cells of the
paper study: each cell's grid impact (f_slide = ½Gπa² as printed, from results/paper-printed-slide-2026-12-22/archive.jsonl.gz)
beside the same impact with f_slide = G a²/(2π) (`--contact-options
'{"sliding_yield_factor": 1/π²}'`), and the paper's numbers where it gives them.

    python3 results/bench/slide_reading.py --run 50:25 150:25     # runs the missing impacts (one core each)
    python3 results/bench/slide_reading.py 50:25 150:25           # prints the table

The runs use the grid's own target (results/cache/targets/<hash>.dump, rebuilt by `sweep run`),
its command line (seed 1, the box centre, --fast, 400 000 steps of 50 ps, one thread) and
write into results/cache/slide/np<N>-v<V>/.
"""
import json
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(__file__))
from archive_records import records  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TARGET = "results/cache/targets/d907c3659ff3bba00cb1bc02393e8c780cc8134495bc20848941dfc06b05ecd6.dump"
FACTOR = 1.0 / math.pi**2
IMPACT = os.environ.get("IMPACT", "target/release/impact")
# The paper's numbers for these cells [P §3.1, §3.3, §4.1, §4.2]; Y from Eq. 11 (Y ∝ v N_p^(1/3))
# scaled to the exemplary 291 where the paper gives no yield.
PAPER = {
    (50, 150.0): {"Y": 291, "d/r": 1.62, "E fraction": 0.003, "U": 8.0e-15, "origin": 1.53e-6},
    (50, 25.0): {"Y": "≈ 48 (Eq. 11)", "U": 1.4e-15, "origin": 1.10e-6},
    (150, 25.0): {"Y": "≈ 70 (Eq. 11)", "U": 2.0e-15},
    (30, 100.0): {"Y": 150},
    (5, 100.0): {"Y": 69},
}


def grid_result(np_, v):
    for d in records(os.path.join(ROOT, "results/paper-printed-slide-2026-12-22/archive.jsonl.gz")):
        if d.get("record") != "job" or d.get("snapshot") or "params_json" not in d:
            continue
        p = json.loads(d["params_json"])["params"]
        if (p["np"], p["v_m_s"], p["seed"], p["shift_x_m"], p["shift_y_m"], p["extra_args"]) == (np_, v, 1, 0.0, 0.0, ["--fast"]):
            r = d.get("result")
            r = r.get("result", r) if isinstance(r, dict) else r
            return json.loads(r) if isinstance(r, str) else r
    return None


def out_dir(np_, v):
    return os.path.join(ROOT, f"results/cache/slide/np{np_}-v{v:g}")


def command(np_, v):
    opts = json.dumps({"sliding_yield_factor": FACTOR})
    return [IMPACT, "run", "--target", TARGET, "--np", str(np_), "--v", f"{v:g}", "--shift-x", "0", "--shift-y", "0",
            "--seed", "1", "--steps", "400000", "--dt", "5e-11", "--threads", "1", "--checkpoint-every", "20000",
            "--fast", "--contact-options", opts, "--out", out_dir(np_, v)]


def observables(r):
    c, e, s = r["crater"], r["ejecta"], r["analysis"]["surface"]
    above = s["top_grain_z_m"] - s["surface_z_m"]
    origin = e.get("mean_origin_depth_m")
    return {
        "V (µm³)": c["volume_m3"] * 1e18, "d (µm)": c["depth_m"] * 1e6, "r (µm)": c["radius_m"] * 1e6,
        "d/r": c.get("aspect_ratio"), "Y": e["yield"], "reflected": e["from_projectile"],
        "U (J)": e.get("spectrum_u_j"), "E fraction": e.get("energy_fraction"),
        "origin below z_s (µm)": None if origin is None else origin * 1e6,
        "origin below top grain (µm)": None if origin is None else (origin + above) * 1e6,
        "stopped at (µs)": r["run"]["simulated_s"] * 1e6,
    }


def fmt(x):
    if x is None:
        return "–"
    if isinstance(x, str):
        return x
    if isinstance(x, int):
        return str(x)
    return f"{x:.3g}"


def main(argv):
    run = "--run" in argv
    cells = [(int(a.split(":")[0]), float(a.split(":")[1])) for a in argv if ":" in a]
    if run:
        procs = []
        for np_, v in cells:
            if not os.path.exists(os.path.join(out_dir(np_, v), "result.json")):
                os.makedirs(os.path.dirname(out_dir(np_, v)), exist_ok=True)
                log = open(out_dir(np_, v) + ".log", "w")
                procs.append(subprocess.Popen(command(np_, v), cwd=ROOT, stdout=log, stderr=subprocess.STDOUT))
        for p in procs:
            p.wait()
    for np_, v in cells:
        print(f"## N_p = {np_}, v = {v:g} m/s")
        print("#   " + " ".join(a if " " not in a and "{" not in a else f"'{a}'" for a in command(np_, v)))
        rows = []
        g = grid_result(np_, v)
        if g:
            rows.append(("as printed, ½Gπa² (grid job)", observables(g)))
        path = os.path.join(out_dir(np_, v), "result.json")
        if os.path.exists(path):
            rows.append(("G a²/(2π)", observables(json.load(open(path)))))
        if not rows:
            print("(no runs)")
            continue
        keys = list(rows[0][1].keys())
        print("reading | " + " | ".join(keys))
        for name, o in rows:
            print(name + " | " + " | ".join(fmt(o[k]) for k in keys))
        p = PAPER.get((np_, v))
        if p:
            print("paper | " + "; ".join(f"{k} {fmt(x)}" for k, x in p.items()))
        print()


if __name__ == "__main__":
    main(sys.argv[1:])
