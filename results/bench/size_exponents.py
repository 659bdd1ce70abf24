#!/usr/bin/env python3
"""Rows 15c and 25b (the N_p exponents β of Eq. 8 and ζ of Eq. 11): is the size dependence one
power law for all projectile sizes, as the paper has it (β = 2/3 "does not change with velocity",
closer to 1 only for large, slow projectiles [P §3.2]; ζ = 1/3 [P §4.1])? For every speed, the
slope of ln q against ln N_p over the cell means of the small (N_p < 100) and the large
(N_p >= 100) projectiles separately, ordinary least squares with its standard error.

Reads the report's results.csv (`sweep report` writes it; the yield there is the one the report
uses, counted in the frame `ejecta_frame` names). Crater quantities only where the crater is
resolved, as the fits take them (depth >= 2R = 1.52 um with a radius, not box-limited; the
report's rule also asks for a found top opening, which the CSV shows as a radius > 0).

    python3 results/bench/size_exponents.py [results/paper/results.csv]
"""
import collections, csv, math, sys

path = sys.argv[1] if len(sys.argv) > 1 else "results/paper/results.csv"
rows = [r for r in csv.DictReader(open(path))
        if r["state"] == "done" and r["snapshot"] == "false" and r["monomer_radius_factor"] == ""]
print(f"{path}: {len(rows)} finished grid runs")


def slope(pts):
    """OLS slope of y on x and its standard error (nan with fewer than 3 points)."""
    n = len(pts)
    mx, my = sum(p[0] for p in pts) / n, sum(p[1] for p in pts) / n
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    b = sum((x - mx) * (y - my) for x, y in pts) / sxx
    if n < 3:
        return b, float("nan")
    res = sum((y - my - b * (x - mx)) ** 2 for x, y in pts)
    return b, math.sqrt(res / (n - 2) / sxx)


def resolved(r):
    return r["box_limited"] != "true" and r["radius_m"] and float(r["radius_m"]) > 0 and float(r["depth_m"]) >= 1.52e-6


speeds = sorted({float(r["v_m_s"]) for r in rows})
for q, name in [("volume_m3", "beta (V)"), ("depth_m", "beta' (d)"), ("yield", "zeta (Y)")]:
    print(f"\n{name}: slope of ln q against ln N_p per speed (cells, slope +- SE)")
    print(f"{'v (m/s)':>8} | {'N_p < 100':>22} | {'N_p >= 100':>22}")
    for v in speeds:
        cells = collections.defaultdict(list)
        for r in rows:
            if float(r["v_m_s"]) != v or not r[q] or float(r[q]) <= 0 or (q != "yield" and not resolved(r)):
                continue
            cells[int(r["np"])].append(float(r[q]))
        out = []
        for lo, hi in [(1, 100), (100, 10**9)]:
            pts = [(math.log(n), math.log(sum(ys) / len(ys))) for n, ys in cells.items() if lo <= n < hi]
            if len(pts) >= 2:
                b, se = slope(pts)
                out.append(f"{len(pts):>2} cells {b:6.3f} +- {se:5.3f}")
            else:
                out.append(f"{'-':>22}")
        print(f"{v:>8g} | {out[0]:>22} | {out[1]:>22}")
