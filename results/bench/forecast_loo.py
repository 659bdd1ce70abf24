#!/usr/bin/env python3
"""Leave-one-out check of the work-left forecast (orchestrator/src/forecast.rs) on a sweep's
finished jobs: each finished job's cost predicted from the others by the same rule (nearest job by
4|Δln steps| + 2|Δln v| + |Δln N_p|, scaled by planned steps), against its own cost (all its
simulated steps at the engine's rate of its last launch, as `JobCost::worker_s`).

    python3 results/bench/forecast_loo.py [results/paper.sqlite] [sweep name]
"""
import math, sqlite3, statistics, sys

db = sys.argv[1] if len(sys.argv) > 1 else "results/paper.sqlite"
name = sys.argv[2] if len(sys.argv) > 2 else "paper"
con = sqlite3.connect(db)
rows = con.execute(
    """SELECT j.np, j.v_m_s, j.steps, r.steps, r.target_grains, r.particle_steps_per_s
       FROM sweep_jobs s JOIN sweeps w ON w.id = s.sweep_id
       JOIN jobs j ON j.hash = s.job_hash JOIN results r ON r.job_hash = j.hash
       WHERE w.name = ? AND j.state = 'done' ORDER BY s.position""", (name,)).fetchall()

# JobCost::worker_s: all simulated steps at the rate of the last launch.
jobs = [(np, v, st, run * (grains + np) / rate) for np, v, st, run, grains, rate in rows if run and grains and rate]
dist = lambda a, b: 4 * abs(math.log(a[2] / b[2])) + 2 * abs(math.log(a[1] / b[1])) + abs(math.log(a[0] / b[0]))
errs, total_pred, total_true = [], 0.0, 0.0
for i, job in enumerate(jobs):
    others = jobs[:i] + jobs[i + 1:]
    near = min(others, key=lambda o: dist(job, o))
    pred = near[3] * job[2] / near[2]
    errs.append(pred / job[3] - 1)
    total_pred += pred
    total_true += job[3]
    print(f"np={job[0]:4d} v={job[1]:5g} steps={job[2]:6d}  cost {job[3]:7.0f} s  predicted {pred:7.0f} s ({100 * (pred / job[3] - 1):+5.0f} %)")
abs_errs = sorted(abs(e) for e in errs)
print(f"{len(jobs)} finished jobs with run times: per job median |error| {100 * statistics.median(abs_errs):.0f} %, "
      f"90th percentile {100 * abs_errs[int(0.9 * (len(abs_errs) - 1))]:.0f} %; "
      f"sum predicted {total_pred / 3600:.1f} h against {total_true / 3600:.1f} h ({100 * (total_pred / total_true - 1):+.0f} %)")
