"""Side-by-side throughput of `impact run` and LAMMPS `pair_style granular` on the same scene.

Both start from the same initial state (the paper-size target with a 50-grain projectile at
150 m/s, as written by `impact run` to initial.dump), integrate the same number of 50 ps steps on
one core, and report particle-steps per second; the ratio is measured in one run, so machine
load affects both alike (the script alternates them `--repeat` times and reports medians).

LAMMPS model (the closest it has, physics.md §3 "cross-check"): `dmt` normal with E, ν and
γ_L = 2γ (so its pull-off 4πγ_L R_eff equals Eq. 2's 8πγR_red), `damping viscoelastic` with
η_n0 = (4/3)M·A / m_eff (so η_n = (4/3) M A a as Eq. 1), `tangential mindlin` (k_t = 8G*a),
`rolling sds`, `twisting marshall`, `fix nve/sphere`, the same skin. Its yield caps are
Coulomb-like, so trajectories differ in detail; the work per step is comparable.

With `--model-only` the scene is the impact's (the relaxed target with the projectile launched, the
initial.dump of a 1-step `impact run`), and the engine side is `bench-step --threads 1
--read-dump` on it: the model alone, like LAMMPS, without the energy ledger `impact run` keeps;
each repeat also runs it with `--ledger`, so the ledger's cost on this target is measured too.

With `--bench-scene` the scene is instead bench-step's (issue 2's benchmark: a loose, unrelaxed
packing at φ 0.36 in the 70.7 µm box hit by 50 grains at 150 m/s), written by `bench-step
--write-dump`, and the engine side is `bench-step --threads 1` on that scene (no energy ledger:
like LAMMPS, the model alone), alternating with LAMMPS in the same run.

Usage (from the repository root, after `cargo build --release`):
    python3 -m venv /tmp/lmp && /tmp/lmp/bin/pip install "lammps==2025.7.22.4.0" mpich
    LD_LIBRARY_PATH=/tmp/lmp/lib /tmp/lmp/bin/python results/bench/lammps_side_by_side.py \
        [--side 70.7e-6] [--steps 500] [--repeat 3] [--target results/cache/paper-target-seed1.dump]
        [--classic-skins] [--model-only] [--bench-scene] [--bench-step target/release/bench-step]
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

R = 0.76e-6
RHO = 2000.0
Y = 54e9
NU = 0.17
GAMMA = 25e-3
A_DAMP = 0.5e-9


def read_dump(path):
    with open(path) as f:
        lines = f.read().split("\n")
    n = int(lines[3])
    bounds = [tuple(map(float, lines[5 + k].split())) for k in range(3)]
    cols = lines[8].split()[2:]
    rows = [dict(zip(cols, map(float, l.split()))) for l in lines[9:9 + n]]
    return bounds, rows


def write_data(path, bounds, rows):
    zlo = min(r["z"] for r in rows) - 2 * R
    zhi = max(r["z"] for r in rows) + 2 * R
    with open(path, "w") as f:
        f.write("impact initial state\n\n%d atoms\n2 atom types\n\n" % len(rows))
        f.write("0 %r xlo xhi\n0 %r ylo yhi\n%r %r zlo zhi\n\n" % (bounds[0][1], bounds[1][1], zlo, zhi))
        f.write("Atoms # sphere\n\n")
        for r in rows:
            f.write("%d %d %r %r %r %r %r\n" % (r["id"], r["type"], 2 * R, RHO, r["x"], r["y"], r["z"]))
        f.write("\nVelocities\n\n")
        for r in rows:
            f.write("%d %r %r %r %r %r %r\n" % (r["id"], r["vx"], r["vy"], r["vz"], r["omegax"], r["omegay"], r["omegaz"]))


def run_lammps(data, steps):
    from lammps import lammps

    m = 4.0 / 3.0 * math.pi * R ** 3 * RHO
    m_eff = m / 2
    M = Y / (2 * (1 - NU ** 2))
    eta_n0 = 4.0 / 3.0 * M * A_DAMP / m_eff
    f_adh = 8 * math.pi * GAMMA * R / 2
    k_roll = 2 * f_adh  # torque per rolling displacement, as the engine's k_r (physics.md §3)
    lmp = lammps(cmdargs=["-log", "none", "-screen", "none"])
    for cmd in [
        "units si",
        "atom_style sphere",
        "atom_modify map array",
        "boundary p p m",
        "comm_modify vel yes",
        "read_data %s" % data,
        "pair_style granular",
        "pair_coeff * * dmt %r %r %r %r damping viscoelastic tangential mindlin NULL 0.0 100.0 "
        "rolling sds %r 0.0 100.0 twisting marshall" % (Y, eta_n0, NU, 2 * GAMMA, k_roll),
        "neighbor %r bin" % (0.1 * R),
        "neigh_modify delay 0 every 1 check yes",
        "fix 1 all nve/sphere",
        "timestep 5e-11",
        "thermo 0",
        "run 0",
    ]:
        lmp.command(cmd)
    n = lmp.get_natoms()
    t0 = time.perf_counter()
    lmp.command("run %d" % steps)
    wall = time.perf_counter() - t0
    lmp.close()
    return n * steps / wall, n


def run_engine(impact, target, out, steps, extra=()):
    subprocess.run(
        [impact, "run", "--target", target, "--np", "50", "--v", "150", "--steps", str(steps),
         "--checkpoint-every", "0", "--threads", "1", "--out", out, *extra],
        check=True, stderr=subprocess.DEVNULL,
    )
    with open(os.path.join(out, "result.json")) as f:
        return json.load(f)["run"]["particle_steps_per_s"]


def run_bench_step(bench_step, steps, dump=None, read=None, ledger=False):
    """bench-step's 1-thread rate (one run) on its own scene, or on the state of the dump `read`;
    optionally writes the scene; with `ledger`, keeping the energy ledger as `impact run` does."""
    cmd = [bench_step, "--threads", "1", "--steps", str(steps), "--repeat", "1"]
    if dump:
        cmd += ["--write-dump", dump]
    if read:
        cmd += ["--read-dump", read]
    if ledger:
        cmd += ["--ledger"]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    row = next(l for l in out.splitlines() if l.split() and l.split()[0] == "1")
    return float(row.split()[1])


def alternate(label, repeat, steps, work, run_ours):
    """Alternates our run and LAMMPS `repeat` times: `run_ours(k)` returns our particle-steps/s and
    the initial-state dump LAMMPS starts from. Prints every pair and the medians' ratio."""
    ours, theirs = [], []
    data, converted = os.path.join(work, "data.lmp"), None
    for k in range(repeat):
        rate, dump = run_ours(k)
        ours.append(rate)
        if dump != converted:
            bounds, rows = read_dump(dump)
            write_data(data, bounds, rows)
            converted = dump
        rate, n = run_lammps(data, steps)
        theirs.append(rate)
        print("repeat %d: %s %.3e, LAMMPS %.3e particle-steps/s (%d grains)" % (k, label, ours[-1], rate, n), flush=True)
    o, t = statistics.median(ours), statistics.median(theirs)
    print("median: %s %.3e, LAMMPS %.3e particle-steps/s on one core; ratio %s/LAMMPS %.2f" % (label, o, t, label, o / t))
    paired = sorted(a / b for a, b in zip(ours, theirs))
    print("ratio of each repeat (ours / the LAMMPS run right after it): %s; median %.2f"
          % (" ".join("%.2f" % r for r in paired), statistics.median(paired)))
    return t


def bench_scene(args):
    work = tempfile.mkdtemp(prefix="side-by-side-bench-")
    dump = os.path.join(work, "bench.dump")
    alternate("bench-step", args.repeat, args.steps, work,
              lambda k: (run_bench_step(args.bench_step, args.steps, dump if k == 0 else None), dump))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--side", type=float, default=70.7e-6)
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--impact", default="target/release/impact")
    ap.add_argument("--target", help="reuse this target dump (e.g. results/cache/paper-target-seed1.dump) instead of building one")
    ap.add_argument("--classic-skins", action="store_true",
                    help="also measure `impact run --classic-skins` in each repeat (the same trajectory with "
                         "the classic uniform skin; a second ratio)")
    ap.add_argument("--bench-scene", action="store_true",
                    help="run both on bench-step's scene (issue 2's benchmark) instead of an impact on --target")
    ap.add_argument("--model-only", action="store_true",
                    help="on the impact's initial state, run bench-step --read-dump (the model without the "
                         "energy ledger, like LAMMPS; and with it) instead of impact run")
    ap.add_argument("--bench-step", default="target/release/bench-step")
    args = ap.parse_args()
    if args.bench_scene:
        return bench_scene(args)
    work = tempfile.mkdtemp(prefix="side-by-side-")
    target = args.target or os.path.join(work, "target.dump")
    if not args.target:
        subprocess.run([args.impact, "target", "--side", repr(args.side), "--seed", "1", "--out", target],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    classic = []
    if args.model_only:
        start = os.path.join(work, "start")
        run_engine(args.impact, target, start, 1)
        dump = os.path.join(start, "initial.dump")
        with_ledger = []

        def run_model(k):
            with_ledger.append(run_bench_step(args.bench_step, args.steps, read=dump, ledger=True))
            print("repeat %d: bench-step --ledger %.3e particle-steps/s" % (k, with_ledger[-1]), flush=True)
            return run_bench_step(args.bench_step, args.steps, read=dump), dump

        t = alternate("bench-step", args.repeat, args.steps, work, run_model)
        w = statistics.median(with_ledger)
        print("median: bench-step --ledger %.3e particle-steps/s; ratio with the ledger/LAMMPS %.2f" % (w, w / t))
        return

    def run_ours(k):
        out = os.path.join(work, "run%d" % k)
        rate = run_engine(args.impact, target, out, args.steps)
        if args.classic_skins:
            classic.append(run_engine(args.impact, target, out + "-classic", args.steps, ["--classic-skins"]))
            print("repeat %d: impact --classic-skins %.3e particle-steps/s" % (k, classic[-1]), flush=True)
        return rate, os.path.join(out, "initial.dump")

    t = alternate("impact", args.repeat, args.steps, work, run_ours)
    if classic:
        c = statistics.median(classic)
        print("median: impact --classic-skins %.3e particle-steps/s; ratio impact/LAMMPS %.2f" % (c, c / t))


if __name__ == "__main__":
    sys.exit(main())
