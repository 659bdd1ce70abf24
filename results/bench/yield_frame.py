"""The frame of the yield (issue 9, rows 24-26, 31, 39): the bed drifts, and the yield depends on the
frame it is counted in.

The target's bottom is free [P §2.1], so the bed takes up the projectile's momentum and drifts down
(by 20 µs, 7-9 µm after N_p = 200-500 at 75-150 m/s). The study measures in the bed's frame
(engine/src/analysis/mod.rs, `Frames`): right for V (a rigid shift A·Δz is no crater), but a grain
that is left behind at rest while the bed falls away from it then counts as ejected. Counted against
the original surface fixed in space (the paper's words: "removed by at least 3.5 µm above the
original surface" [P §4.1]), it does not. Every result.json holds both (`analysis.frames.other`).

Reads the finished grid runs from results/paper/archive (no simulation) and prints per run
the drift, Y and the ML fit of U in both frames, row 24's ratio with either Y, then plain least-squares fits (no bootstrap, so not
the report's intervals) of Y ∝ v^ε N_p^ζ and V ∝ E^ν per N_p regime, with V and Y each in both frames,
over the runs with a resolved crater (d ≥ 2R) for V.

Usage (from the repository root):
    python3 results/bench/yield_frame.py [results/paper/archive]
"""
import json
import sys

import numpy as np

sys.path.insert(0, __import__("os").path.dirname(__file__))
from archive_records import records  # noqa: E402

R = 0.76e-6
GRAIN_KG = 3.68e-15
OMEGA_M3 = 5.141e-18  # the study's volume per grain, box volume over grains (REPORT.md row 5)


def grid_runs(path):
    rows = []
    for o in records(path):
        if o["record"] != "job" or not o.get("result") or o.get("snapshot"):
            continue
        p = json.loads(o["params_json"])["params"]
        if "--fast" not in p["extra_args"] or "--monomer-radius" in p["extra_args"]:
            continue
        a = o["result"]["result"]["analysis"]
        f, e, c = a["frames"], a["ejecta"], a.get("crater") or {}
        other = f["other"]
        assert f["measured_in"] == "bed" and other["frame"] == "lab"
        rows.append({"np": p["np"], "v": p["v_m_s"], "drift": f["bed_drift_m"][2], "Y_bed": e["yield"], "Y_lab": other["yield"],
                     "U_bed": e.get("spectrum_u_j") or 0.0, "U_lab": other.get("spectrum_u_j") or 0.0,
                     "V_bed": c.get("volume_m3") or np.nan, "V_lab": other.get("volume_m3") or np.nan, "d": c.get("depth_m") or 0.0})
    return sorted(rows, key=lambda r: (r["np"], r["v"]))


def lstsq(rows, y, xs):
    X = np.c_[np.ones(len(rows)), *[np.log([x(r) for r in rows]) for x in xs]]
    return np.linalg.lstsq(X, np.log([y(r) for r in rows]), rcond=None)[0][1:]


def main():
    rows = grid_runs(sys.argv[1] if len(sys.argv) > 1 else "results/paper/archive")
    print("# %d finished grid runs (fast mode, impact points pooled); drift = the bed's z displacement by the end time" % len(rows))
    print("# N_p | v (m/s) | drift (µm) | Y bed | Y lab | lab/bed | U bed (J) | U lab (J)")
    for r in rows:
        print("%d | %g | %.2f | %d | %d | %.2f | %.2e | %.2e" % (r["np"], r["v"], r["drift"] * 1e6, r["Y_bed"], r["Y_lab"],
                                                                r["Y_lab"] / r["Y_bed"] if r["Y_bed"] else np.nan, r["U_bed"], r["U_lab"]))
    energy = lambda r: 0.5 * r["np"] * GRAIN_KG * r["v"] ** 2  # noqa: E731
    print("# plain least squares; V over runs with d >= 2R")
    for frame in ("bed", "lab"):
        ys = [r for r in rows if r["Y_" + frame] > 0]
        eps, zeta = lstsq(ys, lambda r: r["Y_" + frame], [lambda r: r["v"], lambda r: r["np"]])
        line = "%s frame: Y ∝ v^ε N_p^ζ: ε = %.3f, ζ = %.3f (%d runs)" % (frame, eps, zeta, len(ys))
        for name, sel in (("N_p < 100", lambda r: r["np"] < 100), ("N_p >= 100", lambda r: r["np"] >= 100)):
            vs = [r for r in rows if sel(r) and r["d"] >= 2 * R and r["V_" + frame] > 0]
            (nu,) = lstsq(vs, lambda r: r["V_" + frame], [energy])
            line += "; V ∝ E^ν, %s: ν = %.3f (%d runs)" % (name, nu, len(vs))
        print(line)
    big = [r for r in rows if r["V_bed"] > 2000 * OMEGA_M3]
    for frame in ("bed", "lab"):
        q = np.array([r["Y_" + frame] * r["np"] ** (1 / 3) / (r["V_bed"] / OMEGA_M3) for r in big])
        print("row 24, Y N_p^(1/3) / (V/Ω) over the %d runs with V > 2000 Ω (V in the bed frame), Y in the %s frame: %.3f ± %.3f (SE)"
              % (len(big), frame, q.mean(), q.std(ddof=1) / np.sqrt(len(q))))


if __name__ == "__main__":
    main()
