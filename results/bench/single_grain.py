"""Does a single grain eject target grains? (issue 9, REPORT.md rows 23a and 29: "for N_p = 1 the
projectile grain is reflected while no target grain joins it" at 100 m/s [P §4.1]; the grid's
N_p = 1 at 75 m/s reflected its grain and ejected 13 target grains.)

N_p = 1 at 75 and 100 m/s into the 30 µm stand-in target of yield_sensitivity.py, in the study's
model and fast mode with the grid's criteria (as sweeps/paper.toml), at three impact points. Prints
per run the reflected projectile grains, the ejected target grains and the crater's depth and
radius, in grain radii.

With --choices: N_p = 1 at 100 m/s at the same three points under the open model choices of
physics.md §6/§11 that could hold a target grain back (spectrum_sensitivity.py's names): Eq. 3's
sliding limit as printed, the Brilliantov damping factor 3/2, the repulsion clamped at zero. Does
any of them give the paper's reflected grain with no target grain?

Usage (from the repository root, after `cargo build --release`):
    python3 results/bench/single_grain.py [--workers 1] [--out results/cache/single-grain] [--choices]
"""
import argparse
import concurrent.futures as cf
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from yield_sensitivity import stand_in_target  # noqa: E402

GRID_ARGS = ["--fast", "--early-stop-options", '{"stable_checks": 2}',
             "--contact-options", '{"sliding_yield_factor": 0.10132118364233778}']
SPEEDS = [75.0, 100.0]
POINTS = [(0.0, 0.0), (7.5e-6, 7.5e-6), (-7.5e-6, 3e-6)]
R = 0.76e-6


# (name, contact options over the study's) for --choices.
CHOICES = [
    ("f_slide as printed, ½Gπa² (§11 #4)", {"sliding_yield_factor": 1.0}),
    ("damping factor 3/2 (Brilliantov, §11 #5)", {"damping_factor": 1.5}),
    ("repulsion clamped f_rep >= 0 (§11 #5)", {"clamp_repulsion": True}),
]


def run(impact, target, out, v, shift, options=None):
    args = GRID_ARGS if options is None else GRID_ARGS[:-1] + [json.dumps({**json.loads(GRID_ARGS[-1]), **options})]
    if not os.path.exists(os.path.join(out, "result.json")):
        subprocess.run([impact, "run", "--target", target, "--np", "1", "--v", repr(v), "--threads", "1",
                        "--checkpoint-every", "0", "--shift-x", repr(shift[0]), "--shift-y", repr(shift[1]),
                        "--out", out, *args], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "result.json")) as f:
        r = json.load(f)
    crater = r.get("crater") or {}
    return r["ejecta"]["from_projectile"], r["ejecta"]["from_target"], crater.get("depth_m") or 0.0, crater.get("radius_m") or 0.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--impact", default="target/release/impact")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--out", default="results/cache/single-grain")
    ap.add_argument("--choices", action="store_true")
    args = ap.parse_args()
    target = stand_in_target(args.impact, args.out)
    if args.choices:
        with cf.ThreadPoolExecutor(args.workers) as pool:
            jobs = {(c, p): pool.submit(run, args.impact, target, os.path.join(args.out, "choice%d-v100-point%d" % (c, p)), 100.0, pt, o)
                    for c, (_, o) in enumerate(CHOICES) for p, pt in enumerate(POINTS)}
            results = {k: f.result() for k, f in jobs.items()}
        print("# N_p = 1 at 100 m/s into the 30 µm stand-in target, grid's fast mode, one open model choice changed from the study's; three impact points")
        print("# choice | reflected projectile grains per point | ejected target grains per point | d (R) per point")
        for c, (name, _) in enumerate(CHOICES):
            rows = [results[(c, p)] for p in range(len(POINTS))]
            print("%s | %s | %s | %s" % (name, " ".join(str(r[0]) for r in rows), " ".join(str(r[1]) for r in rows), " ".join("%.1f" % (r[2] / R) for r in rows)))
        return
    with cf.ThreadPoolExecutor(args.workers) as pool:
        jobs = {(v, p): pool.submit(run, args.impact, target, os.path.join(args.out, "v%g-point%d" % (v, p)), v, pt)
                for v in SPEEDS for p, pt in enumerate(POINTS)}
        results = {k: f.result() for k, f in jobs.items()}
    print("# N_p = 1 into the 30 µm stand-in target, study model, grid's fast mode; three impact points")
    print("# v (m/s) | impact point (µm) | reflected projectile grains | ejected target grains | d (R) | r (R)")
    for (v, p), (refl, tgt, d, r) in sorted(results.items()):
        print("%g | (%g, %g) | %d | %d | %.1f | %.1f" % (v, POINTS[p][0] * 1e6, POINTS[p][1] * 1e6, refl, tgt, d / R, r / R))


if __name__ == "__main__":
    main()
