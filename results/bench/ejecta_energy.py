#!/usr/bin/env python3
"""The ejecta's energies in one run's end state: rotational against translational kinetic energy,
the fitted U of Eq. 13 [P §4.2] with and without the rotational part, and the energies of the
grains that a higher ejection cut would not count.

physics.md §9 takes E = ½m|v|² per ejected grain ("translational only [R]"); the paper does not say.
This reads the run's final.dump (ids, velocities, spins, radii) and its result.json (ejecta ids,
grain mass from E_tot = ½ N_p m v²) and prints, over the ejecta, Σ E_rot / Σ E_trans, the median
per-grain ratio, and U by maximum likelihood on ½m|v|² and on ½m|v|² + ½Iω² (I = 2/5 m R²).
Then, for the cuts of result.json's yield_by_cut above the run's (3.5 µm above z_s), the ejecta
that lie below the higher cut at t_end, with their median energy against that of the rest.

    python3 results/bench/ejecta_energy.py RUN_DIR    # a directory with final.dump and result.json
"""
import json
import sys

import numpy as np

from spectrum_fit_method import ml


def read_dump(path):
    with open(path) as f:
        lines = f.readlines()
    head = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    cols = lines[head].split()[2:]
    data = np.array([[float(x) for x in l.split()] for l in lines[head + 1:] if l.strip()])
    return {c: data[:, k] for k, c in enumerate(cols)}


def main():
    run = sys.argv[1]
    result = json.load(open(f"{run}/result.json"))
    ej = result["ejecta"]
    ids = set(int(i) for i in ej["ids"])
    m = 2.0 * result["impact_energy_j"] / (result["np"] * result["v_m_s"] ** 2)
    d = read_dump(f"{run}/final.dump")
    sel = np.array([int(i) in ids for i in d["id"]])
    v2 = d["vx"][sel] ** 2 + d["vy"][sel] ** 2 + d["vz"][sel] ** 2
    w2 = d["omegax"][sel] ** 2 + d["omegay"][sel] ** 2 + d["omegaz"][sel] ** 2
    r_m = d["radius"][sel]  # m, as every column of the dump (SI)
    e_t = 0.5 * m * v2
    e_r = 0.5 * 0.4 * m * r_m ** 2 * w2
    ok = e_t > 0
    print(f"# {run}: N_p = {result['np']}, v = {result['v_m_s']} m/s, {sel.sum()} ejecta in the dump, grain mass {m:.4e} kg, radius {r_m.max():.3e} m")
    print(f"sum E_trans {e_t.sum():.4e} J  (result.json total_energy_j {ej['total_energy_j']:.4e} J)")
    print(f"sum E_rot   {e_r.sum():.4e} J  ratio {e_r.sum() / e_t.sum():.3f}; median per-grain E_rot/E_trans {np.median(e_r[ok] / e_t[ok]):.3f}")
    u_t, u_tr = ml(e_t[ok]), ml((e_t + e_r)[ok])
    print(f"U (ML) translational {u_t:.3e} J (result.json {ej['spectrum_u_j']:.3e}); with rotation {u_tr:.3e} J, ×{u_tr / u_t:.3f}")
    # Heights above z_s in the frame the analysis measured in (the bed's drift removed when it
    # measured in the bed's frame); the run's own cut lies 3.5 µm above z_s [P §4.1].
    frames = result.get("analysis", {}).get("frames", {})
    drift_z_m = frames.get("bed_drift_m", [0.0, 0.0, 0.0])[2] if frames.get("measured_in") == "bed" else 0.0
    height_m = d["z"][sel] - drift_z_m - (ej["cut_z_m"] - 3.5e-6)
    for c in ej.get("yield_by_cut", []):
        if c["cut_m"] <= 3.5e-6:
            continue
        lost = height_m < c["cut_m"]
        if lost.any() and (~lost).any():
            print(f"cut {c['cut_m'] * 1e6:g} um: {lost.sum()} of {sel.sum()} ejecta below it (yield_by_cut: {ej['yield'] - c['yield']:g}), median E {np.median(e_t[lost]):.2e} J against {np.median(e_t[~lost]):.2e} J for the rest")


if __name__ == "__main__":
    main()
