"""Does the target's construction matter? (issue 9; physics.md §8: "whether that matters for
cratering, compared with algorithm T, is a question worth a measurement".)

The study's targets are built by random sticky insertion (algorithm S: every grain is attached to
the growing network, one or two contacts at a time). The paper fills "grains homogeneously into a
box until the required filling factor is reached" [P §2.1], which algorithm T reads literally:
uniform random centres, geometric de-overlap (the random overlaps become contacts at equilibrium),
then adhesive aggregation at random velocities (`impact target --construction aggregation`). Both
are tuned to the paper's φ = 0.36 and ⟨C⟩ = 2.75 in the interior, so what differs is the network's
history alone.

On the 30 µm stand-in (about 5,200 grains), two target realisations (seeds 1, 2) of each
construction, in the study's model and the grid's fast mode (as sweeps/paper.toml):
  - N_p = 1 at 100 m/s, three impact points (REPORT.md rows 23a, 29: the paper's single grain is
    reflected with no target grain; ours ejects 26-30 on S);
  - N_p = 20 at 150 m/s and at 25 m/s, two impact points each: Y, V, d, r, the ML fit of U
    (Eq. 13; rows 33a-34c: the paper's U is 2.2x ours) and the yield exponent between the two
    speeds, ln(Y150/Y25)/ln 6 (row 25a: the grid's ε is 1.43, the paper's 1).
Prints one block per target and the means of each construction.

Usage (from the repository root, after `cargo build --release`):
    python3 results/bench/target_construction.py [--workers 1] [--out results/cache/target-construction]
"""
import argparse
import concurrent.futures as cf
import json
import math
import os
import subprocess
import sys

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from single_grain import GRID_ARGS, POINTS  # noqa: E402
from ejecta_energy import read_dump  # noqa: E402
from spectrum_fit_method import ml  # noqa: E402
from yield_sensitivity import SHIFTS  # noqa: E402

R = 0.76e-6
# Algorithm T's knobs, tuned on seed 1 to the interior φ = 0.360 and ⟨C⟩ = 2.75 of S (2026-12-24:
# v0 = 0 with 8.5 % surplus gives 0.3600 / 2.750 with no aggregation at all; 0.02 m/s with 6.5 %
# gives 0.3624 / 2.760; 0.05 m/s gives ⟨C⟩ = 2.82 and more).
T_ARGS = ["--construction", "aggregation", "--aggregation-speed", "0.02", "--aggregation-surplus", "0.065"]
TARGETS = [("S", 1, []), ("S", 2, []), ("T", 1, T_ARGS), ("T", 2, T_ARGS)]
# (N_p, v, impact point index, impact point)
CASES = ([(1, 100.0, k, p) for k, p in enumerate(POINTS)] + [(20, 150.0, k, s) for k, s in enumerate(SHIFTS)]
         + [(20, 25.0, k, s) for k, s in enumerate(SHIFTS)])


def network(path, side_m):
    """The contact network (d ≤ 2R) of a target dump: the share of interior grains (more than 5R from
    both faces) in its 2-core (what is left when grains with at most one contact are pruned
    repeatedly: the load-bearing network without its dangling chains), and triangles per grain
    (3-cycles: the rigid local units that double attachments build)."""
    g = read_dump(path)
    p = np.c_[g["x"] % side_m, g["y"] % side_m, g["z"] - g["z"].min()]
    top = p[:, 2].max()
    pairs = cKDTree(p, boxsize=[side_m, side_m, 10.0 * (top + 10 * R)]).query_pairs(2 * R * (1 + 1e-9), output_type="ndarray")
    n = len(p)
    adj = [set() for _ in range(n)]
    for i, j in pairs:
        adj[i].add(j)
        adj[j].add(i)
    degree = np.array([len(a) for a in adj])
    alive = np.ones(n, bool)
    stack = [k for k in range(n) if degree[k] <= 1]
    while stack:
        k = stack.pop()
        if not alive[k]:
            continue
        alive[k] = False
        for m in adj[k]:
            if alive[m]:
                degree[m] -= 1
                if degree[m] <= 1:
                    stack.append(m)
    interior = (p[:, 2] > 5 * R) & (p[:, 2] < top - 5 * R)
    triangles = sum(len(adj[i] & adj[j]) for i, j in pairs) / 3.0
    return alive[interior].mean(), triangles / n


def build(impact, out, seed, extra):
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, "target30.dump")
    if not os.path.exists(path + ".json"):
        subprocess.run([impact, "target", "--side", "30e-6", "--seed", str(seed), "--out", path, *extra], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(path + ".json") as f:
        return path, json.load(f)


def run(impact, target, out, np_, v, shift):
    if not os.path.exists(os.path.join(out, "result.json")):
        subprocess.run([impact, "run", "--target", target, "--np", str(np_), "--v", repr(v), "--threads", "1",
                        "--checkpoint-every", "0", "--shift-x", repr(shift[0]), "--shift-y", repr(shift[1]),
                        "--out", out, *GRID_ARGS], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "result.json")) as f:
        r = json.load(f)
    c = r.get("crater") or {}
    e = r["ejecta"]
    return {"Y": e["yield"], "refl": e["from_projectile"], "tgt": e["from_target"], "E": e.get("energies_j") or [],
            "V": c.get("volume_m3") or math.nan, "d": c.get("depth_m") or math.nan, "r": c.get("radius_m") or math.nan}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--impact", default="target/release/impact")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--out", default="results/cache/target-construction")
    args = ap.parse_args()
    targets = [build(args.impact, os.path.join(args.out, "%s-seed%d" % (m, s)), s, x) for m, s, x in TARGETS]
    with cf.ThreadPoolExecutor(args.workers) as pool:
        jobs = {(t, c): pool.submit(run, args.impact, targets[t][0],
                                    os.path.join(args.out, "%s-seed%d" % TARGETS[t][:2], "np%d-v%g-point%d" % (np_, v, k)), np_, v, pt)
                for t in range(len(TARGETS)) for c, (np_, v, k, pt) in enumerate(CASES)}
        res = {k: f.result() for k, f in jobs.items()}
    print("# 30 µm stand-in targets, study model, grid's fast mode; S = sticky insertion (the study's), T = homogeneous fill,")
    print("# de-overlap and aggregation (%s)" % " ".join(T_ARGS))
    summary = {}
    for t, (m, seed, _) in enumerate(TARGETS):
        st = targets[t][1]
        hist = st["coordination_histogram"]
        c1 = hist[1] / max(1, sum(hist)) if len(hist) > 1 else 0.0
        core, tri = network(targets[t][0], 30e-6)
        print("## %s seed %d: %d grains, interior φ = %.4f, ⟨C⟩ = %.3f, interior grains with one contact %.1f %%, in the 2-core %.1f %%, "
              "triangles per grain %.3f, removed %d"
              % (m, seed, st["grains"], st["interior_filling_factor"], st["mean_coordination"], 100 * c1, 100 * core, tri, st["removed_grains"]))
        one = [res[(t, c)] for c, (n, _, _, _) in enumerate(CASES) if n == 1]
        print("N_p = 1 at 100 m/s: reflected %s; target grains ejected %s; d/R %s"
              % (" ".join(str(r["refl"]) for r in one), " ".join(str(r["tgt"]) for r in one),
                 " ".join("%.1f" % (r["d"] / R) for r in one)))
        row = {"tgt1": np.mean([r["tgt"] for r in one])}
        for v in (150.0, 25.0):
            rs = [res[(t, c)] for c, (n, vv, _, _) in enumerate(CASES) if n == 20 and vv == v]
            e = np.array([x for r in rs for x in r["E"] if x > 0])
            u = ml(e) if len(e) >= 5 else math.nan
            row["Y%g" % v] = np.mean([r["Y"] for r in rs])
            row["U%g" % v] = u
            row["V%g" % v] = np.mean([r["V"] for r in rs])
            row["d%g" % v] = np.mean([r["d"] for r in rs])
            row["dr%g" % v] = np.mean([r["d"] / r["r"] for r in rs])
            print("N_p = 20 at %g m/s: Y %s; V (µm³) %s; d (µm) %s; d/r %s; U (ML, %d ejecta pooled) %.3e J"
                  % (v, " ".join(str(r["Y"]) for r in rs), " ".join("%.0f" % (r["V"] * 1e18) for r in rs),
                     " ".join("%.2f" % (r["d"] * 1e6) for r in rs), " ".join("%.2f" % (r["d"] / r["r"]) for r in rs), len(e), u))
        row["eps"] = math.log(row["Y150"] / row["Y25"]) / math.log(6.0) if row["Y25"] > 0 else math.nan
        print("yield exponent ln(Y150/Y25)/ln 6 = %.2f" % row["eps"])
        summary.setdefault(m, []).append(row)
    print("# means over the two realisations of each construction, and T / S")
    keys = [("tgt1", "target grains ejected by N_p = 1 at 100 m/s"), ("Y150", "Y, N_p = 20 at 150 m/s"), ("Y25", "Y, N_p = 20 at 25 m/s"),
            ("eps", "yield exponent 25 -> 150 m/s"), ("U150", "U at 150 m/s (J)"), ("U25", "U at 25 m/s (J)"),
            ("V150", "V at 150 m/s (m³)"), ("V25", "V at 25 m/s (m³)"), ("d150", "d at 150 m/s (m)"), ("dr150", "d/r at 150 m/s"),
            ("dr25", "d/r at 25 m/s")]
    print("# quantity | S | T | T / S")
    for k, name in keys:
        s = np.mean([r[k] for r in summary["S"]])
        t = np.mean([r[k] for r in summary["T"]])
        print("%s | %.4g | %.4g | %.2f" % (name, s, t, t / s if s else math.nan))


if __name__ == "__main__":
    main()
