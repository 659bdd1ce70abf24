"""How the ejecta's energy spectrum responds to the model choices of physics.md §6 and §11 (issue 9:
the paper's fitted U of Eq. 13 is 2.2× ours in every spectrum cell, REPORT.md rows 33a–34c).

The small stand-in of yield_sensitivity.py (N_p = 20 at 150 m/s into a 30 µm target, 5,000 grains,
two impact points per choice), run in the study's model (sliding limit read as G a²/(2π), the
`sliding_yield_factor` of sweeps/paper.toml) with one choice changed at a time, and in fast mode with
the grid's criteria (`--fast --early-stop-options '{"stable_checks": 2}'`). Prints per choice the
yield, the maximum-likelihood U of p(E) = 2U E/(E+U)³ over the pooled ejecta energies ½m|v|²
(result.json `ejecta.energies_j`), the median energy, and U relative to the study's model. A choice
that moved U by the paper's factor 2.2 with the yield near the study's would be a candidate cause.

Usage (from the repository root, after `cargo build --release`):
    python3 results/bench/spectrum_sensitivity.py [--workers 1] [--out results/cache/spectrum-sensitivity]
"""
import argparse
import concurrent.futures as cf
import json
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from spectrum_fit_method import ml  # noqa: E402
from yield_sensitivity import SHIFTS, stand_in_target  # noqa: E402

STUDY = {"sliding_yield_factor": 0.10132118364233778}
CHOICES = [
    ("study model (Eq. 2 adhesion, Eq. 1 damping, f_slide = G a²/(2π), lever d/2)", {}, []),
    ("damping factor 3/2 (Brilliantov, §11 #5)", {"damping_factor": 1.5}, []),
    ("damping factor 1/2 (diagnostic: half Eq. 1's dissipation)", {"damping_factor": 0.5}, []),
    ("adhesion dmt-reduced (f_adh halved, §6 / §11 #1)", {}, ["--adhesion", "dmt-reduced"]),
    ("repulsion clamped f_rep >= 0 (§11 #5)", {"clamp_repulsion": True}, []),
    ("sliding lever arm R (§11 #6)", {"sliding_lever_arm": "grain-radius"}, []),
    ("f_slide as printed, ½Gπa² (§11 #4)", {"sliding_yield_factor": 1.0}, []),
]


def run(impact, target, out, options, extra, shift):
    if not os.path.exists(os.path.join(out, "result.json")):
        subprocess.run([impact, "run", "--target", target, "--np", "20", "--v", "150", "--fast", "--threads", "1",
                        "--early-stop-options", '{"stable_checks": 2}', "--checkpoint-every", "0",
                        "--shift-x", repr(shift[0]), "--shift-y", repr(shift[1]), "--out", out,
                        "--contact-options", json.dumps({**STUDY, **options}), *extra],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "result.json")) as f:
        r = json.load(f)
    return r["ejecta"]["yield"], r["ejecta"].get("energies_j") or []


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--impact", default="target/release/impact")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--out", default="results/cache/spectrum-sensitivity")
    args = ap.parse_args()
    target = stand_in_target(args.impact, args.out)
    with cf.ThreadPoolExecutor(args.workers) as pool:
        jobs = {(c, s): pool.submit(run, args.impact, target, os.path.join(args.out, "choice%d-shift%d" % (c, s)), o, x, sh)
                for c, (_, o, x) in enumerate(CHOICES) for s, sh in enumerate(SHIFTS)}
        results = {k: f.result() for k, f in jobs.items()}
    print("# N_p = 20 at 150 m/s into a 30 µm target, study model, --fast (stable_checks 2); impact points (0, 0) and (7.5, 7.5) µm")
    print("# choice | Y per impact point | ejecta pooled | U (ML, J) | median E (J) | U / study model")
    base = None
    for c, (name, _, _) in enumerate(CHOICES):
        rows = [results[(c, s)] for s in range(len(SHIFTS))]
        e = np.array([x for _, es in rows for x in es if x > 0])
        u = ml(e)
        base = base or u
        print("%s | %s | %d | %.3e | %.3e | %.2f" % (name, " ".join(str(r[0]) for r in rows), len(e), u, np.median(e), u / base))


if __name__ == "__main__":
    main()
