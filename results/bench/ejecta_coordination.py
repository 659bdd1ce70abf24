#!/usr/bin/env python3
"""Do the slow ejecta come from loosely bound surface grains? For one run directory: every ejected
target grain's coordination before the impact (contacts d ≤ 2R in initial.dump, periodic in x, y),
its depth of origin below z_s and its energy ½m|v|² in final.dump; the maximum-likelihood U of
Eq. 13 [P §4.2] over all target ejecta and by initial coordination, and the coordination histogram
of the target's top 2 µm for comparison. A U that rose with the coordination would point at the
target's dangling surface grains (physics.md §8: the network is mostly tree-like) as the source of
the many slow ejecta behind our low U (REPORT.md, rows 33a–34c).

    python3 results/bench/ejecta_coordination.py RUN_DIR...   # directories with initial.dump, final.dump, result.json
"""
import json
import sys

import numpy as np
from scipy.spatial import cKDTree

from ejecta_energy import read_dump
from spectrum_fit_method import ml


def main(run):
    res = json.load(open(f"{run}/result.json"))
    ejected = sorted(int(i) for i in res["ejecta"]["ids"])
    z_s = res["analysis"]["surface"]["surface_z_m"]
    side = res["target"]["side_m"]
    mass = 2.0 * res["impact_energy_j"] / (res["np"] * res["v_m_s"] ** 2)
    before, after = read_dump(f"{run}/initial.dump"), read_dump(f"{run}/final.dump")
    # Contacts before the impact among the target grains (type 1): centre distance ≤ 2R (+1e-4 R
    # for round-off), periodic in x and y.
    target = before["type"] == 1
    pos = np.c_[before["x"] % side, before["y"] % side, before["z"]][target]
    radius = before["radius"][0]
    pairs = cKDTree(pos, boxsize=[side, side, 1e9]).query_pairs(2 * radius * (1 + 1e-4), output_type="ndarray")
    contacts = np.bincount(pairs.ravel(), minlength=len(pos))
    ids = before["id"][target].astype(int)
    contacts_of, z_of = dict(zip(ids, contacts)), dict(zip(ids, pos[:, 2]))
    energy_of = dict(zip(after["id"].astype(int), 0.5 * mass * (after["vx"] ** 2 + after["vy"] ** 2 + after["vz"] ** 2)))
    ejected = [i for i in ejected if i in contacts_of]
    c0 = np.array([contacts_of[i] for i in ejected])
    depth = np.array([z_s - z_of[i] for i in ejected])
    e = np.array([energy_of[i] for i in ejected])
    surface = (z_s - pos[:, 2]) < 2e-6
    print(f"{run.split('/')[-1][:8]} N_p={res['np']} v={res['v_m_s']}: {len(ejected)} target ejecta; U(ML) all {ml(e):.2e} J")
    print("   surface layer (within 2 um of z_s): C histogram", np.bincount(contacts[surface], minlength=6)[:6], f"mean {contacts[surface].mean():.2f}")
    for lo, hi in [(0, 1), (1, 2), (2, 3), (3, 99)]:
        s = (c0 >= lo) & (c0 < hi)
        if s.sum() >= 5:
            print(f"   C={lo}{'+' if hi == 99 else ''}: n={s.sum():4d} mean depth {depth[s].mean() * 1e6:+.2f} um, median E {np.median(e[s]):.2e} J, U(ML) {ml(e[s]):.2e} J")
        elif s.sum():
            print(f"   C={lo}: n={s.sum()}")
    s = c0 >= 2
    print(f"   C>=2: n={s.sum()} U(ML) {ml(e[s]):.2e} J, mean depth {depth[s].mean() * 1e6:+.2f} um")

if __name__ == "__main__":
    for run in sys.argv[1:]:
        main(run)
