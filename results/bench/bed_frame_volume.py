"""How much does the frame move the crater volume of the large impacts? (issue 9, rows 14-16;
orchestrator/src/frame.rs.)

The study measures V in the frame of the bed, shifted back by the drift of its bottom (the grains
below the volume slab). results/bench/bed_rigidity.py shows that after large impacts the bottom sinks
further than the top layer far from the crater, so that frame lifts the surface back above where it
was. This measures, for the grid runs (no snapshot runs) of the paper size with dumps and a bottom drift of at least
1 µm, V, d and Y in three frames: the bed's (the study's V), the lab's (physics.md §9 literally; the
study's Y), and the frame of the far surface (the final snapshot shifted back by the median z
displacement of the target grains that start within 10 µm of z_s and beyond 0.4 L of the axis),
the last with `impact analyze --lab-frame` on the shifted final dump.

Usage (from the repository root; ~1 min per run, needs target/release/impact):
    python3 results/bench/bed_frame_volume.py > results/bench/bed-frame-volume-$(date +%F).log
"""
import glob
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from archive_records import records  # noqa: E402
from bed_rigidity import load  # noqa: E402


def shifted_dump(path, dz, out):
    """`path` with every z moved by −dz."""
    with open(path) as f:
        lines = f.readlines()
    n = int(lines[3])
    col = lines[8].split()[2:].index("z")
    lo, hi = map(float, lines[7].split())
    lines[7] = "%r %r\n" % (lo - dz, hi - dz)
    for i in range(9, 9 + n):
        f = lines[i].split()
        f[col] = repr(float(f[col]) - dz)
        lines[i] = " ".join(f) + "\n"
    with open(out, "w") as f:
        f.writelines(lines)


def main():
    jobs = {o["hash"]: json.loads(o["params_json"])["params"] for o in records("results/paper/archive") if o["record"] == "job" and not o["snapshot"]}
    print("# N_p | v (m/s) | drift bottom, far surface (µm) | V bed, lab, far-surface (µm³) | far-surface/bed | d bed, lab, far-surface (µm) | Y bed, lab, far-surface")
    rows = []
    for d in sorted(glob.glob("results/runs/*")):
        p = jobs.get(os.path.basename(d))
        if p is None or p["target"]["side_m"] < 7e-5 or not os.path.exists(os.path.join(d, "final.dump")):
            continue
        r = json.load(open(os.path.join(d, "result.json")))
        a = r["analysis"]
        fr = a["frames"]
        if fr["bed_drift_m"][2] > -1e-6 or "--monomer-radius" in p["extra_args"]:
            continue
        side = p["target"]["side_m"]
        ini, fin = load(os.path.join(d, "initial.dump")), load(os.path.join(d, "final.dump"))
        z_s, axis = a["surface"]["surface_z_m"], a["surface"]["impact_xy_m"]
        at = {int(k): j for j, k in enumerate(fin["id"])}
        target = ini["type"] == 1
        ids = ini["id"][target].astype(int)
        kept = np.array([k in at for k in ids])
        x0, y0, z0 = ini["x"][target][kept], ini["y"][target][kept], ini["z"][target][kept]
        dz = fin["z"][np.array([at[k] for k in ids[kept]])] - z0
        rr = np.hypot((x0 - axis[0] + side / 2) % side - side / 2, (y0 - axis[1] + side / 2) % side - side / 2)
        surface_drift = float(np.median(dz[(z0 > z_s - 10e-6) & (rr > 0.4 * side)]))
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "final.dump")
            shifted_dump(os.path.join(d, "final.dump"), surface_drift, out)
            text = subprocess.run(["target/release/impact", "analyze", "--initial", os.path.join(d, "initial.dump"), "--final", out,
                                   "--lab-frame", "--json", "--impact-x", repr(axis[0]), "--impact-y", repr(axis[1])],
                                  check=True, capture_output=True, text=True).stdout
        s = json.loads(text)
        s = s.get("analysis", s)
        c, o = a["crater"], fr["other"]
        v = (c["volume_m3"] * 1e18, o["volume_m3"] * 1e18, s["crater"]["volume_m3"] * 1e18)
        dd = (c["depth_m"] * 1e6, o["depth_m"] * 1e6, s["crater"]["depth_m"] * 1e6)
        y = (a["ejecta"]["yield"], o["yield"], s["ejecta"]["yield"])
        rows.append((p["np"], p["v_m_s"], "%d | %g | %.2f, %.2f | %.0f, %.0f, %.0f | %.3f | %.1f, %.1f, %.1f | %d, %d, %d" % (
            p["np"], p["v_m_s"], fr["bed_drift_m"][2] * 1e6, surface_drift * 1e6, *v, v[2] / v[0], *dd, *y)))
        print(rows[-1][2], flush=True)


if __name__ == "__main__":
    main()
