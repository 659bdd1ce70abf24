#!/usr/bin/env python3
"""Rows 17–20 (the aspect ratio d/r): how much r, and so d/r, depends on the height at which the
crater's opening is measured. The paper measures "the diameter of the crater top opening in two
orthogonal planes" [P §3.3] and names no height; the study measures it 2R below z_s, under the
surface roughness (physics.md §9 [R]). A bowl narrows with depth, so a shallow crater's r is the
most sensitive.

For every finished grid run of the chosen cells whose run directory is kept, `impact analyze`
(the study's frame, the bed's) at depths h = 0 … 4R below z_s: r(h), d/r(h), and r extrapolated
to h = 0 by a straight line through r(1.5R … 4R), the walls below the roughness (the "top
opening" without the rough top layer). Prints per run and the mean per cell group.

    python3 results/bench/radius_depth.py [results/paper.sqlite] [paper] [impact binary]
"""
import json, os, sqlite3, statistics, subprocess, sys

db = sys.argv[1] if len(sys.argv) > 1 else "results/paper.sqlite"
name = sys.argv[2] if len(sys.argv) > 2 else "paper"
impact = sys.argv[3] if len(sys.argv) > 3 else "target/release/impact"
runs_dir = os.path.join(os.path.dirname(db), "runs")
R = 0.76e-6
DEPTHS = [0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0]  # in R
FIT = [1.5, 2.0, 3.0, 4.0]
# The cells of the aspect-ratio rows (N_p, v, snapshot job?, steps): 19a/19b (N_p = 100–500 at
# 10 and 25 m/s), 17 (the exemplary case; also its 1e6-step run of row 37, whose directory is kept
# where the grid run's may not be), 20a (N_p = 10 at 25 m/s).
GROUPS = [("19a: N_p ≥ 100, 10 m/s", lambda n, v, snap, steps: n >= 100 and v == 10 and not snap),
          ("19b: N_p ≥ 100, 25 m/s", lambda n, v, snap, steps: n >= 100 and v == 25 and not snap),
          ("17: N_p = 50, 150 m/s (20 µs, or the 50 µs run of row 37)", lambda n, v, snap, steps: n == 50 and v == 150 and (not snap or steps == 1_000_000)),
          ("20a: N_p = 10, 25 m/s", lambda n, v, snap, steps: n == 10 and v == 25 and not snap)]

con = sqlite3.connect(db)
rows = con.execute(
    """SELECT j.hash, j.np, j.v_m_s, s.snapshot, j.steps, r.result_json FROM sweep_jobs s JOIN sweeps w ON w.id = s.sweep_id
       JOIN jobs j ON j.hash = s.job_hash JOIN results r ON r.job_hash = j.hash
       WHERE w.name = ? AND j.state = 'done' ORDER BY j.v_m_s, j.np""", (name,)).fetchall()


def crater_at(run, res, h):
    a = res["analysis"]
    axis = a["surface"]["impact_xy_m"]
    out = subprocess.run([impact, "analyze", "--initial", os.path.join(run, "initial.dump"), "--final", os.path.join(run, "final.dump"),
                          "--json", "--impact-x", repr(axis[0]), "--impact-y", repr(axis[1]), "--radius-depth", repr(h * R)],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out)["crater"]


def line_at_zero(xs, ys):
    mx, my = statistics.mean(xs), statistics.mean(ys)
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
    return my - slope * mx


print("# r(h)/R at h below z_s (bed frame, as the study measures); d/R; d/r at 2R (the study's), 1R, and with r extrapolated to h = 0 from r(1.5R…4R)")
print(f"{'cell':>11} {'run':>8} {'steps':>7} " + " ".join(f"{'r(' + format(h, 'g') + 'R)':>7}" for h in DEPTHS) + f" {'r_ext':>6} {'d':>6} {'d/r 2R':>7} {'d/r 1R':>7} {'d/r ext':>7}")
groups = {g: [] for g, _ in GROUPS}
for h, np_, v, snap, steps, text in rows:
    group = next((g for g, keep in GROUPS if keep(np_, v, snap, steps)), None)
    run = os.path.join(runs_dir, h)
    if group is None or not os.path.isfile(os.path.join(run, "final.dump")):
        continue
    res = json.loads(text)
    craters = {d: crater_at(run, res, d) for d in DEPTHS}
    r = {d: c["radius_m"] / R for d, c in craters.items()}
    depth = craters[2.0]["depth_m"] / R
    r_ext = line_at_zero(FIT, [r[d] for d in FIT])
    ratios = (craters[2.0]["depth_m"] / craters[2.0]["radius_m"], craters[1.0]["depth_m"] / craters[1.0]["radius_m"], depth / r_ext)
    groups[group].append(ratios)
    print(f"{np_:4d} {v:5g}  {h[:8]} {steps:7d} " + " ".join(f"{r[d]:7.2f}" for d in DEPTHS) + f" {r_ext:6.2f} {depth:6.2f} " + " ".join(f"{x:7.3f}" for x in ratios))
print()
for g, ratios in groups.items():
    if not ratios:
        continue
    means = [statistics.mean(x[k] for x in ratios) for k in range(3)]
    print(f"{g}: {len(ratios)} runs; mean d/r {means[0]:.3f} at 2R (the study's), {means[1]:.3f} at 1R, {means[2]:.3f} with r extrapolated to z_s "
          f"(the study's d/r over these: {means[0] / means[1]:.3f} and {means[0] / means[2]:.3f})")
