#!/usr/bin/env python3
"""Cross-check of the native voxel crater volume (physics.md §9 (b)) against OVITO's
alpha-shape ConstructSurfaceModifier (route (a), the method of Planes et al. 2017 §3.2) with a
probe radius of 3 µm, on the synthetic craters written by `bench-analysis --write-cases DIR`.

For each case, V_ovito = filled_volume(initial) − filled_volume(final) of the whole alpha-shape
(the bed's bottom surface is the same in both and cancels, except in the jiggled "none" case),
V_alpha is `impact analyze --json`'s crater.volume_m3 (the native alpha shape, restricted to
the slab of physics.md §9) and V_voxel its crater.volume_voxel_m3 (the voxel union of probe
balls, physics.md §9 (b)). Coordinates are scaled to µm before OVITO's Delaunay construction.

Usage (from the workspace root, after `cargo build --release -p engine`):
    target/release/bench-analysis --write-cases /tmp/xcases
    python3 results/analysis/ovito_crosscheck.py /tmp/xcases target/release/impact
Needs `pip install ovito` (tested with 3.17.2).
"""
import json
import math
import os
import subprocess
import sys

from ovito.io import import_file
from ovito.modifiers import ConstructSurfaceModifier

PROBE_UM = 3.0


def solid_volume_um3(path):
    data = import_file(path).compute()
    data.particles_.positions_[...] *= 1e6  # m -> µm
    data.cell_[...] *= 1e6
    data.apply(ConstructSurfaceModifier(method=ConstructSurfaceModifier.Method.AlphaShape, radius=PROBE_UM, identify_regions=True))
    return data.attributes["ConstructSurfaceMesh.filled_volume"]


def main():
    cases_dir, impact = sys.argv[1], sys.argv[2]
    carved = {"hemisphere_8um": (8, 8), "ellipsoid_6x10um": (6, 10), "shallow_8x5um": (8, 5), "none": (0, 0)}
    print(f"{'case':18} {'carved µm³':>11} {'OVITO µm³':>10} {'alpha µm³':>10} {'alpha/OVITO':>11} {'voxel µm³':>10} {'voxel/OVITO':>11} {'d µm':>6} {'r µm':>6}")
    for case in sorted(os.listdir(cases_dir)):
        d = os.path.join(cases_dir, case)
        ini, fin = os.path.join(d, "initial.dump"), os.path.join(d, "final.dump")
        v_ovito = solid_volume_um3(ini) - solid_volume_um3(fin)
        out = subprocess.run([impact, "analyze", "--initial", ini, "--final", fin, "--json"], check=True, capture_output=True, text=True)
        crater = json.loads(out.stdout)["crater"]
        v_alpha, v_voxel = crater["volume_m3"] * 1e18, crater["volume_voxel_m3"] * 1e18
        a, c = carved.get(case, (0, 0))
        v_carved = 2.0 / 3.0 * math.pi * a * a * c
        ratio = (lambda v: v / v_ovito if a > 0 else float("nan"))
        print(f"{case:18} {v_carved:11.1f} {v_ovito:10.3f} {v_alpha:10.3f} {ratio(v_alpha):11.6f} {v_voxel:10.1f} {ratio(v_voxel):11.3f}"
              f" {crater['depth_m']*1e6:6.2f} {crater['radius_m']*1e6:6.2f}")


if __name__ == "__main__":
    main()
