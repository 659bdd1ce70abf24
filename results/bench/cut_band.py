#!/usr/bin/env python3
"""Row 39 (the yield's sensitivity to the ejection height): what the grains are that a 10 µm cut
misses and the paper's 3.5 µm one counts. For every finished grid run of a sweep whose run
directory is kept and whose fixed-frame yield is at least 20, the grains of the final dump (fixed
frame, as the dump is) with z_s + 3.5 µm <= z < z_s + 10 µm: how many, how many still rise
(v_z > 0) and when a rising one reaches z_s + 10 µm at its speed (no gravity in the model). If they
rise and arrive soon after the run's end, the count at 10 µm is the 3.5 µm count of a later time:
the sensitivity is the slow ejecta still in flight at 20 µs, not grains the cut decides about.

    python3 results/bench/cut_band.py [results/paper.sqlite] [paper]
"""
import json, os, sqlite3, statistics, sys

db = sys.argv[1] if len(sys.argv) > 1 else "results/paper.sqlite"
name = sys.argv[2] if len(sys.argv) > 2 else "paper"
runs_dir = os.path.join(os.path.dirname(db), "runs")
con = sqlite3.connect(db)
rows = con.execute(
    """SELECT j.hash, j.np, j.v_m_s, r.result_json FROM sweep_jobs s JOIN sweeps w ON w.id = s.sweep_id
       JOIN jobs j ON j.hash = s.job_hash JOIN results r ON r.job_hash = j.hash
       WHERE w.name = ? AND j.state = 'done' AND s.snapshot = 0 ORDER BY j.v_m_s, j.np""", (name,)).fetchall()


def final_grains(path):
    """(z, v_z) of every grain of a LAMMPS text dump."""
    with open(path) as f:
        lines = f.read().splitlines()
    head = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    cols = lines[head].split()[2:]
    iz, ivz = cols.index("z"), cols.index("vz")
    out = []
    for l in lines[head + 1:]:
        p = l.split()
        out.append((float(p[iz]), float(p[ivz])))
    return out


print("# fixed-frame final dumps at the run's end (20 µs; stop = when fast mode stopped integrating the bed, the ejecta carried on ballistically); band = [z_s + 3.5 µm, z_s + 10 µm); t_10 = time a rising band grain needs to reach z_s + 10 µm")
print(f"{'N_p':>4} {'v':>5} {'stop':>6} {'Y(3.5)':>6} {'Y(10)':>6} {'band':>5} {'rising':>6} {'t_10 median':>11} {'t_10 ≤ 20 µs':>12}")
totals = [0, 0, 0]
losses = []
for h, np_, v, text in rows:
    res = json.loads(text)
    lab = (res.get("analysis", {}).get("frames") or {}).get("other") or {}
    y_lab = lab.get("yield", res["ejecta"]["yield"]) if lab.get("frame") == "lab" else res["ejecta"]["yield"]
    dump = os.path.join(runs_dir, h, "final.dump")
    if y_lab < 20 or not os.path.isfile(dump):
        continue
    z_s = res["analysis"]["surface"]["surface_z_m"]
    t_end = res["run"]["steps"] * res["run"]["dt_s"]
    grains = final_grains(dump)
    y35 = sum(1 for z, _ in grains if z >= z_s + 3.5e-6)
    y10 = sum(1 for z, _ in grains if z >= z_s + 10e-6)
    band = [(z, vz) for z, vz in grains if z_s + 3.5e-6 <= z < z_s + 10e-6]
    rising = [(z, vz) for z, vz in band if vz > 0]
    t10 = sorted((z_s + 10e-6 - z) / vz for z, vz in rising)
    soon = sum(1 for t in t10 if t <= 20e-6)
    totals[0] += len(band); totals[1] += len(rising); totals[2] += soon
    losses.append(1 - y10 / y35)
    med = f"{statistics.median(t10) * 1e6:9.1f} µs" if t10 else f"{'–':>11}"
    print(f"{np_:4d} {v:5g} {t_end * 1e6:4.0f}µs {y35:6d} {y10:6d} {len(band):5d} {len(rising):6d} {med} {soon:12d}")
print(f"{len(losses)} runs: the 10 µm cut counts {100 * statistics.mean(losses):.1f} % fewer than the 3.5 µm cut (mean); "
      f"of the {totals[0]} grains between the two, {totals[1]} ({100 * totals[1] / max(totals[0], 1):.0f} %) still rise, "
      f"{totals[2]} ({100 * totals[2] / max(totals[0], 1):.0f} %) reach 10 µm within another 20 µs at their speed")
