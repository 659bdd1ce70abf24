#!/usr/bin/env python3
"""Where the bed is compacted around a crater: a map of the compaction (φ_after − φ_before)/φ̄ in
rings of 5 µm around the impact axis and 5 µm layers below the original surface z_s — the measure
of the report's rows 9–11 (the paper's Fig. 3 normalisation, "relative density, normalized to the
average target density" [P Fig. 3], minus its value before), resolved in lateral distance as well as
depth, to tell the column below the axis (row 9a, the first ring) from the side walls that the
paper's spherical shells (row 11) also sample.

Grains count by centre; φ̄ and z_s are result.json's (`reference_filling`, `surface_z_m`), the axis
is the impact point. Negative values are the cavity (and the ejecta), zero the undisturbed bed.

    python3 results/bench/compaction_map.py RUN_DIR   # a directory with initial.dump, final.dump and result.json
"""
import json
import sys

import numpy as np

from ejecta_energy import read_dump

RING_M = 5e-6
LAYER_M = 5e-6


def main(run):
    result = json.load(open(f"{run}/result.json"))
    surface = result["analysis"]["surface"]
    z_s = surface["surface_z_m"]
    x0, y0 = surface["impact_xy_m"]
    side = result["target"]["side_m"]
    mean = result["analysis"]["structure"]["reference_filling"]
    crater = result["crater"]
    rings = np.arange(0.0, 35e-6 + 1e-12, RING_M)
    layers = np.arange(0.0, 60e-6 + 1e-12, LAYER_M)

    def counts(path):
        g = read_dump(path)
        dx = (g["x"] - x0 + side / 2) % side - side / 2
        dy = (g["y"] - y0 + side / 2) % side - side / 2
        h, _, _ = np.histogram2d(np.hypot(dx, dy), z_s - g["z"], bins=[rings, layers])
        return h, 4.0 / 3.0 * np.pi * np.median(g["radius"]) ** 3

    before, grain = counts(f"{run}/initial.dump")
    after, _ = counts(f"{run}/final.dump")
    volume = np.pi * (rings[1:] ** 2 - rings[:-1] ** 2)[:, None] * LAYER_M
    compaction = (after - before) * grain / volume / mean
    t_us = result["run"]["simulated_s"] * 1e6
    print(f"{run}: N_p = {result['np']}, v = {result['v_m_s']} m/s, state at {t_us:.3g} µs; "
          f"crater depth {crater['depth_m'] * 1e6:.1f} µm, radius {crater['radius_m'] * 1e6:.1f} µm; "
          f"φ̄ = {mean:.4f}, z_s = {z_s * 1e6:.3f} µm")
    print("compaction (φ_after − φ_before)/φ̄; rows: depth below z_s (µm), columns: distance from the axis (µm)")
    print("depth    " + " ".join(f"{a * 1e6:4.0f}–{b * 1e6:<3.0f}" for a, b in zip(rings[:-1], rings[1:])))
    for k, (a, b) in enumerate(zip(layers[:-1], layers[1:])):
        print(f"{a * 1e6:3.0f}–{b * 1e6:<4.0f} " + " ".join(f"{c:+8.2f}" for c in compaction[:, k]))


if __name__ == "__main__":
    main(sys.argv[1])
