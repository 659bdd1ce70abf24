#!/usr/bin/env python3
"""Error of stopping early, as a function of the stop time (issue 7).

A fast run at 50 ps is bit-identical to the reference run up to its stop, so the error of an
early stop at time t is exactly the difference between the state projected from t (free clusters
carried ballistically, the bed with its drift, to 20 us) and the reference's end state. A *probe
run* measures that projection at every check without ever stopping:

    impact run --target results/cache/paper-target-seed1.dump --np 50 --v 150 --out /work/probe \\
        --threads 1 --fast --early-stop-options \\
        '{"check_every_s":5e-7,"bed_kinetic_fraction":1.0,"crater_tolerance":1e-300,"yield_tolerance":1e-300}' \\
        2> probe.log          # (may be stopped once the times of interest are past)

This script reads the probes from such a log (the `impact: step N: unsettled ...` lines) and prints,
for every check (the log's spacing of checks is the replay's), the kinetic criterion and the differences of V, d, r and Y from the reference run
of results/bench/fast_vs_reference.py (re-measured by this build's `impact analyze`, bed frame),
and where a set of early-stop criteria (--kinetic, --crater-tol, --yield-tol) would have stopped.

    python3 results/bench/stop_time_error.py probe.log --np 50 --v 150 [--kinetic 3e-3]

or against any reference-mode run of the same impact, e.g. the paper grid's 20 us snapshot run
(its result.json, analysed by the engine that ran it), replaying the checks every 1 us of the
default from a probe log of checks every 0.5 us, and a stability window of two checks:

    python3 results/bench/stop_time_error.py probe.log --reference-result RUN/result.json \
        --check-every-us 1 --window 2

Standard library only.
"""

import argparse
import json
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fast_vs_reference  # noqa: E402  (its run directories and its re-analysis)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PROBE = re.compile(r"impact: step (\d+): unsettled kinetic energy ([0-9.e+-]+) E_tot.*crater Some\(\[([^\]]+)\]\), yield Some\((\d+)\)")


def reference(args):
    """The reference run's V, d, r, Y: from --reference-result, or measured as
    fast_vs_reference.py measures it."""
    if args.reference_result:
        res = json.load(open(args.reference_result))
        return [res["crater"]["volume_m3"], res["crater"]["depth_m"], res["crater"]["radius_m"], res["ejecta"]["yield"]]
    run = fast_vs_reference.run_dir(args.work, args.np, args.v, "reference")
    res = json.load(open(os.path.join(run, "result.json")))
    a = fast_vs_reference.reanalyze(argparse.Namespace(work=args.work, impact=args.impact, frame="bed"), args.np, args.v, "reference", res)
    return [a["crater"]["volume_m3"], a["crater"]["depth_m"], a["crater"]["radius_m"], a["ejecta"]["yield"]]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("log")
    p.add_argument("--np", type=int, help="with --v: the fast_vs_reference.py case of the reference")
    p.add_argument("--v", type=float)
    p.add_argument("--reference-result", help="result.json of a reference-mode run of the same impact instead")
    p.add_argument("--check-every-us", type=float, default=None, help="replay only the checks at multiples of this (us)")
    p.add_argument("--min-time-us", type=float, default=5.0, help="no stop before this time (us)")
    p.add_argument("--window", type=int, default=1,
                   help="the crater and yield must agree with each of this many previous checks (the engine's stable_checks)")
    p.add_argument("--dt", type=float, default=5e-11)
    p.add_argument("--impact", default=os.path.join(ROOT, "target", "release", "impact"))
    p.add_argument("--work", default=os.path.join(ROOT, "results", "cache", "fast-vs-ref"))
    p.add_argument("--kinetic", type=float, default=3e-3, help="bed_kinetic_fraction of the criteria to replay")
    p.add_argument("--crater-tol", type=float, default=0.02)
    p.add_argument("--yield-tol", type=float, default=0.03)
    args = p.parse_args()
    if not args.reference_result and (args.np is None or args.v is None):
        p.error("give --np and --v, or --reference-result")
    ref = reference(args)
    print(f"# probes of {args.log}; reference {args.reference_result or f'N_p = {args.np}, v = {args.v:g} m/s'} (20 us): "
          f"V={ref[0]:.4e} m3 d={ref[1]:.4e} m r={ref[2]:.4e} m Y={ref[3]}")
    print(f"# replayed criteria: kinetic fraction < {args.kinetic:g}, crater within {args.crater_tol:g} and yield within "
          f"{args.yield_tol:g} of each of the {args.window} previous check(s), checks every "
          f"{args.check_every_us or 'logged'} us from {args.min_time_us:g} us")
    print(f"{'t_us':>6} {'kinetic':>9} {'V':>8} {'d':>8} {'r':>8} {'Y':>8}  stop")
    history, stopped = [], False
    for line in open(args.log):
        m = PROBE.search(line)
        if not m:
            continue
        step, kinetic = int(m.group(1)), float(m.group(2))
        t_us = step * args.dt * 1e6
        if args.check_every_us and abs(t_us / args.check_every_us - round(t_us / args.check_every_us)) > 1e-6:
            continue
        if t_us < args.min_time_us - 1e-9:
            continue  # the engine makes no check before min_time_s
        now = [float(x) for x in m.group(3).split(",")] + [int(m.group(4))]
        diffs = [100 * (a - b) / abs(b) for a, b in zip(now, ref)]
        mark = ""
        if kinetic < args.kinetic:
            # As the engine: a check whose kinetic test fails has no analysis, and a window
            # needs that many analysed checks right before this one.
            if not stopped and len(history) >= args.window:
                stable = True
                for previous in history[-args.window:]:
                    crater = all(abs(a - b) <= args.crater_tol * max(abs(a), abs(b)) for a, b in zip(now[:3], previous[:3]))
                    yld = abs(now[3] - previous[3]) <= max(args.yield_tol * max(now[3], previous[3]), 1)
                    stable = stable and crater and yld
                if stable:
                    mark, stopped = "<- stops here", True
            history.append(now)
        else:
            history = []
        print(f"{t_us:6.2f} {kinetic:9.2e} " + " ".join(f"{d:+7.2f}%" for d in diffs) + f"  {mark}")

if __name__ == "__main__":
    main()
