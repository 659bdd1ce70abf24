#!/usr/bin/env python3
"""Rows 35c, 35d (the mean depth of origin below the highest grain centre of the target): is the
difference to the paper's 1.10 ± 0.07 µm (N_p = 50, 25 m/s) and 1.53 ± 0.05 µm (150 m/s) [P §4.2]
one offset of the reference height, common to both speeds? The paper measures from "the original
surface" and does not say how it places it.

For each of the two cells, the target ejecta of every finished grid impact pooled: mean depth of
origin below the highest grain centre (each impact's own target) ± its standard error over the
ejecta; the offset ours − paper with the combined error; the two offsets' difference; and their
inverse-variance mean, the one offset that would serve both.

    python3 results/bench/origin_offset.py [results/paper.sqlite] [paper]
"""
import json, math, sqlite3, statistics, sys

db = sys.argv[1] if len(sys.argv) > 1 else "results/paper.sqlite"
name = sys.argv[2] if len(sys.argv) > 2 else "paper"
PAPER = {25.0: (1.10e-6, 0.07e-6), 150.0: (1.53e-6, 0.05e-6)}
con = sqlite3.connect(db)
offsets = []
print("# N_p = 50; depths of origin below the highest grain centre of the initial target (µm), target ejecta of every impact pooled")
for v, (paper, paper_se) in PAPER.items():
    depths, impacts = [], 0
    for (text,) in con.execute(
            """SELECT r.result_json FROM sweep_jobs s JOIN sweeps w ON w.id = s.sweep_id JOIN jobs j ON j.hash = s.job_hash
               JOIN results r ON r.job_hash = j.hash WHERE w.name = ? AND j.state = 'done' AND s.snapshot = 0 AND j.np = 50 AND j.v_m_s = ?""",
            (name, v)):
        res = json.loads(text)
        surface = res["analysis"]["surface"]
        lift = surface["top_grain_z_m"] - surface["surface_z_m"]
        depths += [d + lift for d in res["ejecta"]["origin_depths_m"]]
        impacts += 1
    if len(depths) < 2:
        print(f"v = {v:g} m/s: fewer than two ejecta")
        continue
    mean, se = statistics.mean(depths), statistics.stdev(depths) / math.sqrt(len(depths))
    off, off_se = mean - paper, math.hypot(se, paper_se)
    offsets.append((off, off_se))
    print(f"v = {v:g} m/s: {len(depths)} ejecta of {impacts} impact(s): {mean * 1e6:.3f} ± {se * 1e6:.3f}; paper {paper * 1e6:.2f} ± {paper_se * 1e6:.2f}; "
          f"ours − paper {off * 1e6:+.3f} ± {off_se * 1e6:.3f} ({abs(off) / off_se:.1f} σ)")
if len(offsets) == 2:
    (a, sa), (b, sb) = offsets
    diff, diff_se = b - a, math.hypot(sa, sb)
    w = [1 / sa ** 2, 1 / sb ** 2]
    common = (w[0] * a + w[1] * b) / sum(w)
    common_se = 1 / math.sqrt(sum(w))
    chi2 = ((a - common) / sa) ** 2 + ((b - common) / sb) ** 2
    print(f"difference of the offsets (150 − 25 m/s): {diff * 1e6:+.3f} ± {diff_se * 1e6:.3f} µm ({abs(diff) / diff_se:.1f} σ)")
    print(f"one common offset: {common * 1e6:+.3f} ± {common_se * 1e6:.3f} µm (χ² = {chi2:.2f} for 1 degree of freedom); "
          f"shifted by it, ours would read {(offsets[0][0] - common + PAPER[25.0][0]) * 1e6:.2f} and {(offsets[1][0] - common + PAPER[150.0][0]) * 1e6:.2f} µm")
