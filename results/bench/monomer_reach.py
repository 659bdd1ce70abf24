#!/usr/bin/env python3
"""Row 19b's lead: does the crater's reach beyond the projectile come from the bed or from the
aggregate projectile breaking up?

The grid's aggregates (aspect_by_size.py) dig craters whose opening radius is r ≈ r_p + a reach
that depends on the speed but hardly on the projectile's radius r_p, so d/r grows with N_p where the
paper found it fixed [P §3.3]. Two readings predict different craters for a rigid sphere:
  - self-similar (the reach is the aggregate's own: its fragments spreading sideways as it breaks up,
    the "constant summand" Pacheco-Vázquez & Ruiz-Suárez 2011 found for breaking impactors, which
    the paper cites in §3.3): a rigid sphere's crater scales with its radius at a fixed speed,
    r = r_3R · k/3, d = d_3R · k/3 (strength-regime scaling: r/a depends on ρv²/Y only);
  - additive (the reach is set by the bed, on a length of its own): r = r_3R + (k − 3) R.
The grid holds one rigid sphere, the monomer of radius 3R of the earlier study (`[[monomers]]`,
10–30 m/s, reference mode). This runs a second one, of radius k R (default 5R, the r_p of
N_p ≈ 45), at one of those speeds on the grid's target with the grid's model (the same
`extra_args`, the radius replaced), and prints both against the two predictions.

    python3 results/bench/monomer_reach.py [--db results/paper.sqlite] [--impact target/release/impact]
        [--radius 5] [--v 30] [--out results/cache/monomer-reach-5R-30]

monomer-reach-2026-12-25.log holds two runs: `--radius 5 --v 30` and `--radius 7 --v 20`.

The run is reference mode (the monomer has no fast mode), 400 000 steps of one thread: about
35–60 min of one core, with a frame every 1 µs (`--dump-every 20000`, 20 × 14 MB), each analysed
(≈ 10 s) for the crater's growth in time. An existing `--out` with result.json is read, not run again.
"""
import argparse
import json
import os
import sqlite3
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from aspect_by_size import GRAIN_RADIUS_M, projectile_radius_m, resolved  # noqa: E402

PROBES_UM = [1.5, 3.0, 4.5]


def grid_monomers(db):
    """(k, v, result, params) of every finished monomer job in the database."""
    con = sqlite3.connect(db)
    out = []
    for p, t in con.execute("SELECT j.params_json, r.result_json FROM jobs j JOIN results r ON r.job_hash = j.hash "
                            "WHERE j.state = 'done' AND j.params_json LIKE '%--monomer-radius%'"):
        params, res = json.loads(p)["params"], json.loads(t)
        args = params["extra_args"]
        out.append((float(args[args.index("--monomer-radius") + 1]), res["v_m_s"], res, params))
    return sorted(out, key=lambda x: (x[0], x[1]))


def aggregates_at(db, v):
    """Mean (r, d) per N_p of the grid's finished aggregate impacts at speed v (non-snapshot)."""
    con = sqlite3.connect(db)
    cells = {}
    for np_, t in con.execute("""SELECT j.np, r.result_json FROM sweep_jobs s JOIN jobs j ON j.hash = s.job_hash
                                 JOIN results r ON r.job_hash = j.hash
                                 WHERE j.state = 'done' AND s.snapshot = 0 AND j.v_m_s = ?
                                   AND j.params_json NOT LIKE '%--monomer-radius%'""", (v,)):
        c = json.loads(t)["crater"]
        cells.setdefault(np_, []).append((c["radius_m"], c["depth_m"]))
    return {n: tuple(sum(x[i] for x in xs) / len(xs) for i in (0, 1)) + (len(xs),) for n, xs in sorted(cells.items())}


def run(impact, target, out, k, v, extra):
    if not os.path.exists(os.path.join(out, "result.json")):
        subprocess.run([impact, "run", "--target", target, "--np", "1", "--v", repr(v), "--monomer-radius", repr(k),
                        "--seed", "1", "--shift-x", "0", "--shift-y", "0", "--dt", "5e-11", "--threads", "1",
                        "--checkpoint-every", "20000", "--dump-every", "20000", "--out", out, *extra],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "result.json")) as f:
        return json.load(f)


def analyze(impact, run_dir, final, *options):
    """The `crater` object of `impact analyze` of a run's initial.dump against `final`."""
    text = subprocess.run([impact, "analyze", "--initial", os.path.join(run_dir, "initial.dump"), "--final", final,
                           "--json", *options], check=True, capture_output=True, text=True).stdout
    return json.loads(text)["crater"]


def history(impact, out):
    """(t, r, d) of every 1 µs frame of the run: when the opening is set against the penetration."""
    frames = sorted(f for f in os.listdir(os.path.join(out, "frames")) if f.endswith(".dump"))
    rows = []
    for f in frames:
        c = analyze(impact, out, os.path.join(out, "frames", f))
        rows.append((int(f.split("-")[1].split(".")[0]) * 5e-11, c["radius_m"], c["depth_m"]))
    return rows


def radius_with_probe(impact, run_dir, res, probe_m):
    """r of a finished run's final state re-measured with another probe-sphere radius."""
    axis = res["analysis"]["surface"]["impact_xy_m"]
    return analyze(impact, run_dir, os.path.join(run_dir, "final.dump"), "--impact-x", repr(axis[0]),
                   "--impact-y", repr(axis[1]), "--probe-radius", repr(probe_m))["radius_m"]


def kept_runs_at(db, v):
    """(N_p, run directory, result) of the grid's aggregates at speed v whose run directory is kept."""
    runs = os.path.join(os.path.dirname(db), "runs")
    con = sqlite3.connect(db)
    out = []
    for h, np_, t in con.execute("""SELECT j.hash, j.np, r.result_json FROM sweep_jobs s JOIN jobs j ON j.hash = s.job_hash
                                    JOIN results r ON r.job_hash = j.hash WHERE j.state = 'done' AND s.snapshot = 0
                                    AND j.v_m_s = ? ORDER BY j.np, j.seed""", (v,)):
        if os.path.isfile(os.path.join(runs, h, "final.dump")):
            out.append((np_, os.path.join(runs, h), json.loads(t)))
    return out


def row(label, k, v, r, d):
    a = k * GRAIN_RADIUS_M
    print(f"{label:>34} {k:4.1f} {v:5.0f} {a * 1e6:6.2f} {k ** 3:6.0f} {r * 1e6:6.2f} {d * 1e6:6.2f} {d / r:5.2f} "
          f"{(r - a) * 1e6:6.2f} {r / a:5.2f} {d / a:5.2f}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--db", default="results/paper.sqlite")
    ap.add_argument("--impact", default="target/release/impact")
    ap.add_argument("--radius", type=float, default=5.0, help="radius of the new rigid sphere in grain radii")
    ap.add_argument("--v", type=float, default=30.0, help="its speed (m/s); one the grid's 3R monomer ran at")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    monomers = grid_monomers(a.db)
    base = next((m for m in monomers if m[0] == 3.0 and m[1] == a.v), None)
    if base is None:
        raise SystemExit(f"monomer_reach: the database holds no finished 3R monomer at {a.v} m/s")
    _, _, base_res, base_params = base
    extra = list(base_params["extra_args"])
    i = extra.index("--monomer-radius")
    del extra[i:i + 2]
    out = a.out or f"results/cache/monomer-reach-{a.radius:g}R-{a.v:g}"
    new = run(a.impact, base_res["target"]["path"], out, a.radius, a.v, extra)

    print("# rigid spheres (monomers) of radius a = k R, reference mode, 20 µs, the grid's target and model")
    print(f"{'':>34} {'k':>4} {'v':>5} {'a µm':>6} {'m/m_g':>6} {'r µm':>6} {'d µm':>6} {'d/r':>5} "
          f"{'r−a':>6} {'r/a':>5} {'d/a':>5}")
    for k, v, res, _ in monomers:
        c = res["crater"]
        row("grid monomer", k, v, c["radius_m"], c["depth_m"])
    c = new["crater"]
    row(f"this run ({out})", a.radius, a.v, c["radius_m"], c["depth_m"])
    b = base_res["crater"]
    s = a.radius / 3.0
    row("self-similar from 3R (×k/3)", a.radius, a.v, b["radius_m"] * s, b["depth_m"] * s)
    row("additive reach from 3R (r + (k−3)R)", a.radius, a.v, b["radius_m"] + (a.radius - 3.0) * GRAIN_RADIUS_M,
        b["depth_m"] * s)
    rs, ra = b["radius_m"] * s, b["radius_m"] + (a.radius - 3.0) * GRAIN_RADIUS_M
    print(f"# r of this run on the line from the additive ({ra * 1e6:.2f} µm, 0) to the self-similar "
          f"({rs * 1e6:.2f} µm, 1) prediction: {(c['radius_m'] - ra) / (rs - ra):.2f}")
    print(f"# its d against the self-similar d: {c['depth_m'] / (b['depth_m'] * s):.3f}")
    print(f"# run: {new['run']['steps']} steps, {new['run']['wall_s']:.0f} s wall, "
          f"{new['run']['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s; yield {new['ejecta']['yield']}")

    print(f"\n# this run's crater in time (its 1 µs frames, `impact analyze`): r, d, and each as a fraction of its 20 µs value")
    print(f"{'t µs':>5} {'r µm':>6} {'d µm':>6} {'r/r_end':>8} {'d/d_end':>8}")
    for t, r, d in history(a.impact, out):
        print(f"{t * 1e6:5.1f} {r * 1e6:6.2f} {d * 1e6:6.2f} {r / c['radius_m']:8.3f} {d / c['depth_m']:8.3f}")

    print("\n# the reach is not the probe's: r of the final state re-measured with probe spheres of 1.5 and 4.5 µm "
          "(the study's 3 µm), this run and the grid's kept runs at 25 m/s")
    print(f"{'run':>12} {'N_p':>4} {'r_p µm':>7} " + " ".join(f"{'r(' + format(p, 'g') + ' µm)':>10}" for p in PROBES_UM))
    checks = [("this run", None, a.radius * GRAIN_RADIUS_M, out, new)]
    checks += [("grid " + os.path.basename(d)[:6], n, projectile_radius_m(n), d, res)
               for n, d, res in kept_runs_at(a.db, 25.0)]
    for label, n, rp, d, res in checks:
        rs = [radius_with_probe(a.impact, d, res, p * 1e-6) for p in PROBES_UM]
        print(f"{label:>12} {'—' if n is None else n:>4} {rp * 1e6:7.2f} " + " ".join(f"{r * 1e6:10.2f}" for r in rs))

    for v in sorted({25.0, a.v}):
        cells = aggregates_at(a.db, v)
        if not cells:
            continue
        print(f"\n# the grid's aggregates at {v:g} m/s (mean over impacts): r_p = R (N_p/φ)^(1/3), the reach r − r_p")
        print(f"{'N_p':>5} {'n':>2} {'r_p µm':>7} {'r µm':>6} {'d µm':>6} {'r−r_p':>6} {'r/r_p':>6} {'d/r_p':>6}")
        for n, (r, d, count) in cells.items():
            if not resolved(d, r):
                continue  # no crater resolved (N_p = 1 at 25 m/s)
            rp = projectile_radius_m(n)
            print(f"{n:5d} {count:2d} {rp * 1e6:7.2f} {r * 1e6:6.2f} {d * 1e6:6.2f} {(r - rp) * 1e6:6.2f} {r / rp:6.2f} {d / rp:6.2f}")


if __name__ == "__main__":
    main()
