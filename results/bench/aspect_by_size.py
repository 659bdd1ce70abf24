#!/usr/bin/env python3
"""The aspect ratio d/r of large, slow projectiles cell by cell (rows 19a, 19b of physics.md §10).

The paper studied N_p = 100–500 at 10 and 25 m/s and found d/r "not to change further for such
large impactor sizes", fixed at around 0.8 (10 m/s) and 1.6 (25 m/s) [P §3.3]; rows 19a/19b pool
those cells. This prints, per speed, each cell's d/r (mean over its impacts, resolved craters, as
the report reads them) and the least-squares slope of ln(d/r) against
ln N_p over the cells, which is 0 if d/r stays fixed.

    python3 results/bench/aspect_by_size.py results/paper.sqlite
"""
import math
import sqlite3
import sys

GRAIN_RADIUS_M = 0.76e-6


def main():
    con = sqlite3.connect(sys.argv[1] if len(sys.argv) > 1 else "results/paper.sqlite")
    rows = con.execute(
        "SELECT j.np, j.v_m_s, r.depth_m, r.radius_m, r.aspect_ratio, j.params_json FROM jobs j JOIN results r ON r.job_hash = j.hash "
        "JOIN sweep_jobs sj ON sj.job_hash = j.hash WHERE sj.snapshot = 0 AND j.np >= 100 AND j.v_m_s IN (10, 25)"
    ).fetchall()
    by = {}
    for np_, v, d, r, ar, params in rows:
        # Monomer runs (`--monomer-radius`) are another projectile; an unresolved crater has no d/r
        # (no crater at these speeds is box-limited: the report lists those).
        if "--monomer-radius" in params or ar is None or not (r > 0 and d >= 2 * GRAIN_RADIUS_M):
            continue
        by.setdefault(v, {}).setdefault(np_, []).append(ar)
    for v in sorted(by):
        cells = sorted(by[v].items())
        print(f"v = {v:g} m/s: " + ", ".join(f"N_p = {n}: {sum(a) / len(a):.3f} ({len(a)} impact{'s' if len(a) > 1 else ''})" for n, a in cells))
        xs = [math.log(n) for n, a in cells]
        ys = [math.log(sum(a) / len(a)) for n, a in cells]
        mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
        sxx = sum((x - mx) ** 2 for x in xs)
        b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
        res = [y - my - b * (x - mx) for x, y in zip(xs, ys)]
        se = math.sqrt(sum(e * e for e in res) / (len(xs) - 2) / sxx) if len(xs) > 2 else float("nan")
        every = [x for n, a in cells for x in a]
        print(f"  pooled d/r {sum(every) / len(every):.3f} over {len(every)} impacts; slope d ln(d/r) / d ln N_p = {b:.3f} ± {se:.3f} over {len(cells)} cells")


if __name__ == "__main__":
    main()
