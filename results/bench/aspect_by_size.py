#!/usr/bin/env python3
"""The aspect ratio d/r of large, slow projectiles cell by cell (rows 19a, 19b of physics.md §10).

The paper studied N_p = 100–500 at 10 and 25 m/s and found d/r "not to change further for such
large impactor sizes", fixed at around 0.8 (10 m/s) and 1.6 (25 m/s) [P §3.3]; rows 19a/19b pool
those cells. This prints, per speed, each cell's d/r (mean over its impacts, resolved craters, as
the report reads them) and the least-squares slope of ln(d/r) against
ln N_p over the cells, which is 0 if d/r stays fixed. Then it splits d/r into its two lengths: the
slopes of ln d and of ln r against ln N_p (the paper draws d ∝ N_p^{1/3} [P Fig. 6b]; a fixed d/r
needs r to follow), and each against the projectile's radius r_p = R (N_p/φ)^{1/3} (physics.md §2,
φ = 0.36): d/r_p, and r − r_p, the crater's reach beyond the projectile's own width. Speeds 5–75 m/s:
from 100 m/s on N_p = 500 digs a box-limited crater (the report leaves it out).

    python3 results/bench/aspect_by_size.py results/paper.sqlite

With `--compare A/results.csv B/results.csv` it reads two committed reports instead (every finished,
non-snapshot, non-monomer impact; box-limited ones left out) and prints, for each cell both ran,
d, r, d/r and the reach r − r_p side by side, and per speed the slope of ln(d/r) against ln N_p
over the common cells with N_p ≥ 50: the grid with Eq. 3's sliding limit as printed
(results/paper-printed-slide-2026-12-22/) against the study's reading (results/paper/).
"""
import csv
import math
import sqlite3
import sys

GRAIN_RADIUS_M = 0.76e-6
PROJECTILE_FILLING = 0.36


def slope(xs, ys):
    """Least-squares slope of ys against xs and its standard error (nan below 3 points)."""
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    res = [y - my - b * (x - mx) for x, y in zip(xs, ys)]
    se = math.sqrt(sum(e * e for e in res) / (len(xs) - 2) / sxx) if len(xs) > 2 else float("nan")
    return b, se


def mean(xs):
    return sum(xs) / len(xs)


def projectile_radius_m(n):
    """r_p = R (N_p/φ)^{1/3}, a sphere cut at φ = 0.36 (physics.md §2)."""
    return GRAIN_RADIUS_M * (n / PROJECTILE_FILLING) ** (1 / 3)


def resolved(d, r):
    """A crater with an opening at the height of r and a floor at least 2R down (the report's rule)."""
    return r > 0 and d >= 2 * GRAIN_RADIUS_M


def cells_of_csv(path):
    """{(v, N_p): [(d/r, d, r)]} of a report's results.csv, as `cells_of_db` reads the database."""
    by = {}
    for row in csv.DictReader(open(path)):
        if row["state"] != "done" or row["snapshot"] == "true" or row["monomer_radius_factor"] or row.get("box_limited") == "true":
            continue
        d, r = float(row["depth_m"]), float(row["radius_m"])
        if not row["aspect_ratio"] or not resolved(d, r):
            continue
        by.setdefault((float(row["v_m_s"]), int(row["np"])), []).append((d / r, d, r))
    return by


def compare(path_a, path_b):
    a, b = cells_of_csv(path_a), cells_of_csv(path_b)
    common = sorted(set(a) & set(b))
    print(f"A = {path_a}, B = {path_b}: {len(common)} cells in common")
    print("   v   N_p | A: d (µm)  r (µm)   d/r  reach | B: d (µm)  r (µm)   d/r  reach | d/r B/A")
    for v, n in common:
        rp = projectile_radius_m(n)
        line = f"{v:5g} {n:5d}"
        for runs in (a[(v, n)], b[(v, n)]):
            d, r = mean([x[1] for x in runs]), mean([x[2] for x in runs])
            line += f" |   {d * 1e6:6.2f}  {r * 1e6:6.2f} {mean([x[0] for x in runs]):5.3f} {(r - rp) * 1e6:6.2f}"
        line += f" | {mean([x[0] for x in b[(v, n)]]) / mean([x[0] for x in a[(v, n)]]):.3f}"
        print(line)
    for v in sorted({v for v, _ in common}):
        sizes = [n for w, n in common if w == v and n >= 50]
        if len(sizes) < 2:
            continue
        xs = [math.log(n) for n in sizes]
        fa = slope(xs, [math.log(mean([x[0] for x in a[(v, n)]])) for n in sizes])[0]
        fb = slope(xs, [math.log(mean([x[0] for x in b[(v, n)]])) for n in sizes])[0]
        print(f"v = {v:g} m/s, N_p = {', '.join(map(str, sizes))}: slope d ln(d/r) / d ln N_p A {fa:.3f}, B {fb:.3f}")


def cells_of_db(path):
    """{(v, N_p): [(d/r, d, r)]} of the grid's database, N_p ≥ 100 at 5–75 m/s."""
    con = sqlite3.connect(path)
    rows = con.execute(
        "SELECT j.np, j.v_m_s, r.depth_m, r.radius_m, r.aspect_ratio, j.params_json FROM jobs j JOIN results r ON r.job_hash = j.hash "
        "JOIN sweep_jobs sj ON sj.job_hash = j.hash WHERE sj.snapshot = 0 AND j.np >= 100 AND j.v_m_s <= 75"
    ).fetchall()
    by = {}
    for np_, v, d, r, ar, params in rows:
        # Monomer runs (`--monomer-radius`) are another projectile; an unresolved crater has no d/r
        # (no crater at these speeds is box-limited: the report lists those).
        if "--monomer-radius" in params or ar is None or not resolved(d, r):
            continue
        by.setdefault((v, np_), []).append((ar, d, r))
    return by


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--compare":
        return compare(sys.argv[2], sys.argv[3])
    by = cells_of_db(sys.argv[1] if len(sys.argv) > 1 else "results/paper.sqlite")
    for v in sorted({v for v, _ in by}):
        cells = sorted((n, runs) for (w, n), runs in by.items() if w == v)
        print(f"v = {v:g} m/s: " + ", ".join(f"N_p = {n}: {mean([a for a, _, _ in runs]):.3f} ({len(runs)} impact{'s' if len(runs) > 1 else ''})" for n, runs in cells))
        xs = [math.log(n) for n, _ in cells]
        b, se = slope(xs, [math.log(mean([a for a, _, _ in runs])) for _, runs in cells])
        every = [a for _, runs in cells for a, _, _ in runs]
        print(f"  pooled d/r {mean(every):.3f} over {len(every)} impacts; slope d ln(d/r) / d ln N_p = {b:.3f} ± {se:.3f} over {len(cells)} cells")
        bd, sed = slope(xs, [math.log(mean([d for _, d, _ in runs])) for _, runs in cells])
        br, ser = slope(xs, [math.log(mean([r for _, _, r in runs])) for _, runs in cells])
        print(f"  slope of ln d {bd:.3f} ± {sed:.3f}, of ln r {br:.3f} ± {ser:.3f} (cell means)")
        for n, runs in cells:
            rp = projectile_radius_m(n)
            d, r = mean([d for _, d, _ in runs]), mean([r for _, _, r in runs])
            print(f"    N_p = {n:3d}: r_p {rp * 1e6:5.2f} µm, d {d * 1e6:5.2f} µm = {d / rp:.2f} r_p, r {r * 1e6:5.2f} µm = r_p + {(r - rp) * 1e6:5.2f} µm")


if __name__ == "__main__":
    main()
