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
    ej = res['ejecta']; ids = np.array(sorted(int(i) for i in ej['ids']))
    zs = res['analysis']['surface']['surface_z_m']
    m = 2.0 * res["impact_energy_j"] / (res["np"] * res["v_m_s"] ** 2)
    a = read_dump(f"{run}/initial.dump"); f = read_dump(f"{run}/final.dump")
    L = res['target']['side_m']
    tgt = a['type'] == 1
    pos = np.c_[a['x'] % L, a['y'] % L, a['z']]
    # contacts d <= 2R (+1e-4 R), periodic in x, y
    tree = cKDTree(pos[tgt], boxsize=[L, L, 1e9])
    R = a['radius'][0]
    pairs = tree.query_pairs(2*R*(1+1e-4), output_type='ndarray')
    C = np.bincount(pairs.ravel(), minlength=tgt.sum())
    tid = a['id'][tgt].astype(int)
    Cmap = dict(zip(tid, C)); zmap = dict(zip(tid, pos[tgt][:,2]))
    fid = f['id'].astype(int); v2 = f['vx']**2+f['vy']**2+f['vz']**2
    emap = dict(zip(fid, 0.5*m*v2))
    tgt_ids = [i for i in ids if i in Cmap]
    c0 = np.array([Cmap[i] for i in tgt_ids]); dep = np.array([zs - zmap[i] for i in tgt_ids]); e = np.array([emap[i] for i in tgt_ids])
    # surface population: target grains within 2 um of z_s
    surf = (zs - pos[tgt][:,2]) < 2e-6
    print(f"{run.split('/')[-1][:8]} N_p={res['np']} v={res['v_m_s']}: {len(tgt_ids)} target ejecta; U(ML) all {ml(e):.2e} J")
    print(f"   surface layer (within 2 um of z_s): C histogram", np.bincount(C[surf], minlength=6)[:6], f"mean {C[surf].mean():.2f}")
    for lo, hi in [(0,1),(1,2),(2,3),(3,99)]:
        s = (c0>=lo)&(c0<hi)
        if s.sum()>=5:
            print(f"   C={lo}{'+' if hi==99 else ''}: n={s.sum():4d} mean depth {dep[s].mean()*1e6:+.2f} um, median E {np.median(e[s]):.2e} J, U(ML) {ml(e[s]):.2e} J")
        elif s.sum(): print(f"   C={lo}: n={s.sum()}")
    s = c0>=2
    print(f"   C>=2: n={s.sum()} U(ML) {ml(e[s]):.2e} J, mean depth {dep[s].mean()*1e6:+.2f} um")


if __name__ == "__main__":
    for run in sys.argv[1:]:
        main(run)
