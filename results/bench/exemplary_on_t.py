"""The exemplary impact (N_p = 50 at 150 m/s, impact 0) on a paper-size target built by algorithm T
instead of the study's S (issue 9; physics.md §8; the stand-in comparison is target_construction.py).

Builds the 70.7 µm target with `impact target --construction aggregation` (the knobs of
target_construction.py), then runs on it, with the grid's model and projectile (seed 1, shift 0):
  - the state at 2 µs (`--steps 40000`, no fast mode), as the grid's snapshot job: crater depth
    (row 8), the column's compaction below the floor as row 9a reads it (peak of the 5 µm running
    mean of (φ_after − φ_before)/φ̄ below the crater floor) and the shells' peak (row 11);
  - the grid's fast-mode run to 20 µs: Y, d/r, V, d, r, the ejecta energy fraction, the mean depth
    of origin, the ML fit of U (rows 6, 17, 36, 35b, 34c) and the column compaction (row 10a).
Prints them beside the same quantities of the grid's S runs, read from their run directories
(`--s-snapshot`, `--s-run`: directories holding result.json).

Usage (from the repository root, after `cargo build --release`; the two runs in parallel, ≈ 40 min of two cores):
    python3 results/bench/exemplary_on_t.py --s-snapshot S_2US_DIR --s-run S_20US_DIR [--out results/cache/paper-T]
"""
import argparse
import concurrent.futures as cf
import json
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from single_grain import GRID_ARGS  # noqa: E402
from spectrum_fit_method import ml  # noqa: E402
from target_construction import T_ARGS, network  # noqa: E402

STUDY_CONTACT = GRID_ARGS[GRID_ARGS.index("--contact-options"):][:2]
WINDOW_M = 5e-6


def impact_run(impact, target, out, extra):
    if not os.path.exists(os.path.join(out, "result.json")):
        subprocess.run([impact, "run", "--target", target, "--np", "50", "--v", "150", "--seed", "1", "--shift-x", "0",
                        "--shift-y", "0", "--dt", "5e-11", "--threads", "1", "--checkpoint-every", "20000", "--out", out,
                        *extra], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "result.json")) as f:
        return json.load(f)


def column_peak(r):
    """Row 9a/10a's measure: the peak of the 5 µm running mean of (φ_after − φ_before)/φ̄ below the floor."""
    a = r["analysis"]
    mean = a["structure"]["reference_filling"]
    floor = a["crater"]["depth_m"]
    bins = [(b["lo_m"], b["hi_m"], (b["filling_final"] - b["filling_initial"]) / mean)
            for b in a["structure"]["column_profile"] if b["lo_m"] >= floor]
    centres = np.array([0.5 * (lo + hi) for lo, hi, _ in bins])
    values = np.array([c for _, _, c in bins])
    running = [values[np.abs(centres - c) < 0.5 * WINDOW_M].mean() for c in centres]
    k = int(np.argmax(running))
    return running[k], bins[k][0] - floor


def shell_peak(r):
    """Row 11's measure: the highest (φ_after − φ_before)/φ̄ of the spherical shells."""
    s = r["analysis"]["structure"]
    return max((b["filling_final"] - b["filling_initial"]) / s["reference_filling"] for b in s["shell_profile"])


def summary(r2, r20):
    c2, e = r2["analysis"]["crater"], r20["analysis"]["ejecta"]
    c = r20["analysis"]["crater"]
    energies = np.array([x for x in e["energies_j"] if x > 0])
    col2, at2 = column_peak(r2)
    col20, _ = column_peak(r20)
    return [("crater depth at 2 µs (µm; paper ≈ 20)", c2["depth_m"] * 1e6),
            ("column compaction at 2 µs (row 9a; paper ≈ +20 %)", 100 * col2),
            ("  its depth below the floor (µm)", at2 * 1e6),
            ("shell compaction peak at 2 µs (row 11; paper ≈ +25 %)", 100 * shell_peak(r2)),
            ("column compaction at 20 µs (row 10a; paper ≈ +10 %)", 100 * col20),
            ("yield Y (paper 291)", e["yield"]),
            ("d/r (paper 1.62)", c["aspect_ratio"]),
            ("V (µm³)", c["volume_m3"] * 1e18),
            ("d (µm)", c["depth_m"] * 1e6),
            ("r (µm)", c["radius_m"] * 1e6),
            ("ejecta energy fraction (%; paper 0.3)", 100 * e["energy_fraction"]),
            ("mean depth of origin (µm; paper 1.53)", e["mean_origin_depth_m"] * 1e6),
            ("U, ML fit (1e-15 J; paper 8.0)", ml(energies) * 1e15),
            ("simulated time (µs)", r20["run"]["simulated_s"] * 1e6)]


def load(d):
    with open(os.path.join(d, "result.json")) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--impact", default="target/release/impact")
    ap.add_argument("--out", default="results/cache/paper-T")
    ap.add_argument("--s-snapshot", required=True, help="the grid's 2 µs snapshot run of the exemplary impact (S target)")
    ap.add_argument("--s-run", required=True, help="the grid's fast run of the exemplary impact (S target)")
    ap.add_argument("--s-target", help="the grid's target dump, for its network statistics")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    target = os.path.join(args.out, "target.dump")
    if not os.path.exists(target + ".json"):
        subprocess.run([args.impact, "target", "--side", "70.7e-6", "--seed", "1", "--out", target, *T_ARGS], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(target + ".json") as f:
        st = json.load(f)
    with cf.ThreadPoolExecutor(2) as pool:
        f2 = pool.submit(impact_run, args.impact, target, os.path.join(args.out, "snap2"), ["--steps", "40000", *STUDY_CONTACT])
        f20 = pool.submit(impact_run, args.impact, target, os.path.join(args.out, "run"), ["--steps", "400000", *GRID_ARGS])
        t2, t20 = f2.result(), f20.result()
    s = summary(load(args.s_snapshot), load(args.s_run))
    t = summary(t2, t20)
    print("# exemplary impact N_p = 50 at 150 m/s (seed 1, shift 0), study model; S = the grid's target (sticky insertion),")
    print("# T = %s: %d grains, interior φ = %.4f, ⟨C⟩ = %.3f, removed %d"
          % (" ".join(T_ARGS), st["grains"], st["interior_filling_factor"], st["mean_coordination"], st["removed_grains"]))
    for name, path in (("S", args.s_target), ("T", target)):
        if path:
            core, tri = network(path, 70.7e-6)
            print("# %s network: interior grains in the 2-core %.1f %%, triangles per grain %.3f" % (name, 100 * core, tri))
    print("# quantity | S | T | T / S")
    for (name, a), (_, b) in zip(s, t):
        print("%s | %.4g | %.4g | %.2f" % (name, a, b, b / a if a else float("nan")))


if __name__ == "__main__":
    main()
