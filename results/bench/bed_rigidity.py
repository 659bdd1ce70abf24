"""Does the bed drift as a rigid body? (issue 9; orchestrator/src/frame.rs, the frame of each
observable.)

The engine measures in the frame of the bed, shifted back by the drift of the grains below the
volume slab (the bed's bottom; engine/src/analysis/mod.rs, `Frames`). That is right if the bed moves
rigidly. From the initial and final dumps of every finished grid run of the paper size that still
has its run directory (results/runs/<job hash>/), this prints per run the z displacement (µm, by the
end time) of:
  bottom      the median over target grains starting below the slab's lower face (the engine's drift),
  bottom-axis the same for those within L/4 of the impact axis, bottom-far beyond 0.4 L,
  surface-far target grains starting within 10 µm of z_s and beyond 0.4 L of the axis (the top
              layer far from the crater),
  cm          the mean over all target grains, and "bound" the rigid bed's drift if it took all the
              projectile's momentum from t = 0 (N_p v / (N_p + N_t) · t_end, t_end the final dump's time),
then both frames' Y and, for runs whose yields differ, the projectile grains above the yield cut in
each frame (the frames' difference in the split by origin).

Usage (from the repository root; ~1 min):
    python3 results/bench/bed_rigidity.py > results/bench/bed-rigidity-$(date +%F).log
"""
import glob
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from archive_records import records  # noqa: E402


def load(path):
    with open(path) as f:
        lines = f.readlines()
    n = int(lines[3])
    header = lines[8].split()[2:]
    a = np.loadtxt(lines[9:9 + n])
    out = {h: a[:, i] for i, h in enumerate(header)}
    out["step"] = int(lines[1])
    return out


def main():
    jobs = {o["hash"]: json.loads(o["params_json"])["params"] for o in records("results/paper/archive") if o["record"] == "job"}
    print("# N_p | v (m/s) | t_end (µs) | bottom | bottom-axis | bottom-far | surface-far | cm | bound | (µm) | Y bed | Y lab | projectile above cut: lab, bed")
    out = []
    for d in sorted(glob.glob("results/runs/*")):
        h = os.path.basename(d)
        p = jobs.get(h)
        if p is None or p["target"]["side_m"] < 7e-5 or not os.path.exists(os.path.join(d, "final.dump")):
            continue
        r = json.load(open(os.path.join(d, "result.json")))
        a = r["analysis"]
        side = p["target"]["side_m"]
        ini, fin = load(os.path.join(d, "initial.dump")), load(os.path.join(d, "final.dump"))
        slab_lo, z_s = a["crater"]["slab_z_m"][0], a["surface"]["surface_z_m"]
        axis = a["surface"]["impact_xy_m"]
        at = {int(k): j for j, k in enumerate(fin["id"])}
        target = ini["type"] == 1
        ids = ini["id"][target].astype(int)
        kept = np.array([k in at for k in ids])
        idx = np.array([at[k] for k in ids[kept]])
        x0, y0, z0 = ini["x"][target][kept], ini["y"][target][kept], ini["z"][target][kept]
        dz = fin["z"][idx] - z0
        dx = (x0 - axis[0] + side / 2) % side - side / 2
        dy = (y0 - axis[1] + side / 2) % side - side / 2
        rr = np.hypot(dx, dy)
        below = z0 < slab_lo
        med = lambda m: np.median(dz[m]) * 1e6  # noqa: E731
        t_end = fin["step"] * p["dt_s"]  # the final dump's time
        n_t = int(target.sum())
        bound = p["np"] * p["v_m_s"] / (p["np"] + n_t) * t_end * 1e6
        fr = a["frames"]
        y_bed, y_lab = a["ejecta"]["yield"], fr["other"]["yield"]
        proj = ""
        if y_bed != y_lab:
            cut, drift = a["ejecta"]["cut_z_m"], fr["bed_drift_m"][2]
            pz = fin["z"][fin["type"] == 2]
            proj = " | %d, %d" % ((pz > cut).sum(), (pz - drift > cut).sum())
        out.append((p["np"], p["v_m_s"], "%d | %g | %.1f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | | %d | %d%s" % (
            p["np"], p["v_m_s"], t_end * 1e6, med(below), med(below & (rr < side / 4)), med(below & (rr > 0.4 * side)),
            med((z0 > z_s - 10e-6) & (rr > 0.4 * side)), dz.mean() * 1e6, bound, y_bed, y_lab, proj)))
    for _, _, line in sorted(out):
        print(line)


if __name__ == "__main__":
    main()
