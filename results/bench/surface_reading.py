#!/usr/bin/env python3
"""Yield and depth of origin under two readings of the paper's "original surface" (issue 9).

For each reference run of fast_vs_reference.py (results/cache/fast-vs-ref/ref-*), counts the
grains whose final centre (bed frame when result.json records the drift) is at least 3.5 or
5 um above (a) z_s, the mean probe-exterior surface of physics.md §9, and (b) the highest grain
centre of the initial target, and gives the mean depth of origin of the ejected target grains
below the same height. The paper says other cut heights change Y by about 5 % [P §4.1].

    python3 results/bench/surface_reading.py [--work results/cache/fast-vs-ref]

Standard library only.
"""
import argparse
import glob
import json
import os


def heights(path):
    lines = open(path).read().split("\n")
    head = next(k for k, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    cols = lines[head].split()[2:]
    iid, iz = cols.index("id"), cols.index("z")
    return {int(f[iid]): float(f[iz]) for f in (l.split() for l in lines[head + 1:] if l.strip())}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--work", default=os.path.join(os.path.dirname(__file__), "..", "cache", "fast-vs-ref"))
    args = p.parse_args()
    for d in sorted(glob.glob(os.path.join(args.work, "ref-np*"))):
        if not os.path.exists(os.path.join(d, "result.json")):
            continue
        r = json.load(open(os.path.join(d, "result.json")))
        s = r["analysis"]["surface"]
        drift = ((r["analysis"].get("frames") or {}).get("bed_drift_m") or [0, 0, 0])[2]
        z0, z1 = heights(os.path.join(d, "initial.dump")), heights(os.path.join(d, "final.dump"))
        target_ids = {g for g in z0 if g <= r["target"]["grains"]}
        print(f"## {os.path.basename(d)}: z_s {s['surface_z_m'] * 1e6:.3f} um, highest grain centre "
              f"{s['top_grain_z_m'] * 1e6:.3f} um, bed drift {drift * 1e6:.3f} um")
        for name, base in [("z_s", s["surface_z_m"]), ("highest grain", s["top_grain_z_m"])]:
            for above in (3.5e-6, 5e-6):
                ejected = [g for g, z in z1.items() if z - drift >= base + above]
                depths = [base - z0[g] for g in ejected if g in target_ids]
                mean = sum(depths) / len(depths) if depths else float("nan")
                print(f"   cut {name} + {above * 1e6:.1f} um: Y = {len(ejected):4d}; "
                      f"mean depth of origin below {name} {mean * 1e6:.3f} um")


if __name__ == "__main__":
    main()
