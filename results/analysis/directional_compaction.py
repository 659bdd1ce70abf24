#!/usr/bin/env python3
"""Compaction around the impact point by direction (issue 9, row 12): where the shell-averaged
compaction maximum of the exemplary impact comes from.

For each run directory given (initial.dump, final.dump, result.json of `impact run`), target
grains (type 1) below z_s are binned by their minimum-image distance from (x0, y0, z_s) in 2.5 µm
bins and by direction: 'down' (within 35° of straight down), 'mid' (35–60°), 'side' (more than
60° from the vertical). Final positions are taken in the bed frame (the analysis's
`frames.bed_drift_m` subtracted), as the engine's profiles are. Printed per direction: the bin
centre (µm), F/I − 1 (counts after / before − 1), and the count before; then per direction the
radius of the largest F/I − 1 and the crater depth and radius of the run.

    python3 results/analysis/directional_compaction.py results/runs/<hash> [...]
"""
import json
import math
import sys

BIN = 2.5e-6
CONES = (("down", 0.0, 35.0), ("mid", 35.0, 60.0), ("side", 60.0, 90.0))


def targets(path, shift):
    out = []
    with open(path) as f:
        for line in f:
            if line.startswith("ITEM: ATOMS"):
                break
        for line in f:
            t = line.split()
            if t[1] == "1":
                out.append((float(t[2]) - shift[0], float(t[3]) - shift[1], float(t[4]) - shift[2]))
    return out


def histogram(points, x0, y0, zs, lx, ly):
    h = {}
    for x, y, z in points:
        if z > zs:
            continue
        dx = (x - x0 + lx / 2) % lx - lx / 2
        dy = (y - y0 + ly / 2) % ly - ly / 2
        dz = z - zs
        r = math.sqrt(dx * dx + dy * dy + dz * dz)
        if r == 0.0:
            continue
        angle = math.degrees(math.acos(min(1.0, -dz / r)))
        cone = next(name for name, lo, hi in CONES if lo <= angle <= hi)
        key = (cone, int(r / BIN))
        h[key] = h.get(key, 0) + 1
    return h


def main(dirs):
    for d in dirs:
        res = json.load(open(f"{d}/result.json"))
        a = res["analysis"]
        zs = a["surface"]["surface_z_m"]
        x0, y0 = a["surface"]["impact_xy_m"]
        drift = a["frames"]["bed_drift_m"] if a.get("frames") else [0.0, 0.0, 0.0]
        side = res["target"]["side_m"]
        t_us = res["run"]["simulated_s"] * 1e6
        hi = histogram(targets(f"{d}/initial.dump", (0, 0, 0)), x0, y0, zs, side, side)
        hf = histogram(targets(f"{d}/final.dump", drift), x0, y0, zs, side, side)
        print(f"# {d}: t = {t_us:.3g} us, crater d = {res['crater']['depth_m'] * 1e6:.3g} um, r = {res['crater']['radius_m'] * 1e6:.3g} um")
        for cone, _, _ in CONES:
            cells = []
            best = None
            for k in range(4, 26):
                n_i, n_f = hi.get((cone, k), 0), hf.get((cone, k), 0)
                if n_i == 0:
                    continue
                c = n_f / n_i - 1.0
                cells.append(f"{(k + 0.5) * BIN * 1e6:.1f}:{c:+.2f}({n_i})")
                if n_i >= 100 and (best is None or c > best[1]):
                    best = ((k + 0.5) * BIN, c)
            print(f"{cone:5s} max {best[1]:+.2f} at {best[0] * 1e6:.1f} um | " + "  ".join(cells))


if __name__ == "__main__":
    main(sys.argv[1:])
