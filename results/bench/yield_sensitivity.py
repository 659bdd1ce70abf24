"""How the ejecta yield responds to the model choices of physics.md §6 and §11 (issue 9: our
yield at N_p = 50, 150 m/s is about twice the paper's 291).

A small, cheap stand-in for the exemplary impact: N_p = 20 at 150 m/s into a 30 µm target
(5,000 grains), `--fast` (stops when the crater and ejecta have settled), two impact points per
choice, so that a choice's effect can be read against the scatter between impact points. Prints
per choice the yield Y, crater volume V and depth d of each run, their means and the mean yield
relative to the default model.

Usage (from the repository root, after `cargo build --release`):
    python3 results/bench/yield_sensitivity.py [--workers 2] [--out results/cache/yield-sensitivity]
"""
import argparse
import concurrent.futures as cf
import json
import math
import os
import subprocess

CHOICES = [
    ("default (Eq. 2 adhesion, Eq. 1 damping, f_slide as printed, lever d/2)", []),
    ("adhesion dmt-reduced (f_adh halved, §6 / §11 #1)", ["--adhesion", "dmt-reduced"]),
    ("damping factor 3/2 (Brilliantov, §11 #5)", ["--contact-options", '{"damping_factor": 1.5}']),
    ("repulsion clamped f_rep >= 0 (§11 #5)", ["--contact-options", '{"clamp_repulsion": true}']),
    ("f_slide / pi^2 (Eq. 3 read as G a^2/(2 pi), §11 #4)", ["--contact-options", '{"sliding_yield_factor": 0.10132118364233778}']),
    ("sliding lever arm R (§11 #6)", ["--contact-options", '{"sliding_lever_arm": "grain-radius"}']),
]
SHIFTS = [(0.0, 0.0), (7.5e-6, 7.5e-6)]


def run(impact, target, out, extra, shift):
    if not os.path.exists(os.path.join(out, "result.json")):
        subprocess.run([impact, "run", "--target", target, "--np", "20", "--v", "150", "--fast", "--threads", "1",
                        "--checkpoint-every", "0", "--shift-x", repr(shift[0]), "--shift-y", repr(shift[1]),
                        "--out", out, *extra], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "result.json")) as f:
        r = json.load(f)
    crater = r.get("crater") or {}
    return r["ejecta"]["yield"], crater.get("volume_m3") or math.nan, crater.get("depth_m") or math.nan


def stand_in_target(impact, out):
    """The stand-in's 30 µm target (seed 1), made once in `out`; its path."""
    os.makedirs(out, exist_ok=True)
    target = os.path.join(out, "target30.dump")
    if not os.path.exists(target):
        subprocess.run([impact, "target", "--side", "30e-6", "--seed", "1", "--out", target], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return target


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--impact", default="target/release/impact")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="results/cache/yield-sensitivity")
    args = ap.parse_args()
    target = stand_in_target(args.impact, args.out)
    jobs = {}
    with cf.ThreadPoolExecutor(args.workers) as pool:
        for c, (name, extra) in enumerate(CHOICES):
            for s, shift in enumerate(SHIFTS):
                out = os.path.join(args.out, "choice%d-shift%d" % (c, s))
                jobs[(c, s)] = pool.submit(run, args.impact, target, out, extra, shift)
        results = {k: f.result() for k, f in jobs.items()}
    base = None
    print("# N_p = 20 at 150 m/s into a 30 µm target, --fast; impact points (0, 0) and (7.5, 7.5) µm")
    print("# choice | Y per impact point | V (µm³) | d (µm) | mean Y | mean Y / default")
    for c, (name, _) in enumerate(CHOICES):
        rows = [results[(c, s)] for s in range(len(SHIFTS))]
        y = [r[0] for r in rows]
        mean_y = sum(y) / len(y)
        base = base or mean_y
        v = " ".join("%.0f" % (r[1] * 1e18) for r in rows)
        d = " ".join("%.2f" % (r[2] * 1e6) for r in rows)
        print("%s | %s | %s | %s | %.1f | %.2f" % (name, " ".join(str(k) for k in y), v, d, mean_y, mean_y / base))


if __name__ == "__main__":
    main()
