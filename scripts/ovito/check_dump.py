"""Opens LAMMPS text dumps in OVITO and prints, per file, the particle count, the types present and
whether the per-grain columns (velocities, angular velocities, radius) were recognised.

Usage: python check_dump.py FILE.dump [FILE.dump ...]   (needs `pip install ovito`)
Prints one JSON object per file; exit status 1 if a file cannot be read.
"""
import json
import sys

from ovito.io import import_file


def describe(path):
    pipeline = import_file(path)
    data = pipeline.compute()
    particles = data.particles
    types = sorted({int(t) for t in particles.particle_types[...]}) if particles.particle_types is not None else []
    return {
        "path": path,
        "count": particles.count,
        "types": types,
        "has_velocity": "Velocity" in particles,
        "has_angular_velocity": "Angular Velocity" in particles,
        "has_radius": "Radius" in particles,
        "cell_periodic": [bool(p) for p in data.cell.pbc],
    }


def main():
    status = 0
    for path in sys.argv[1:]:
        try:
            print(json.dumps(describe(path)))
        except Exception as exc:  # report and go on with the other files
            print(json.dumps({"path": path, "error": str(exc)}))
            status = 1
    sys.exit(status)


if __name__ == "__main__":
    main()
