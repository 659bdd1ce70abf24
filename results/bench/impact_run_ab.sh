#!/usr/bin/env bash
# A/B throughput of two `impact` binaries on the same impact, alternating in one run so that
# machine noise hits both alike: each round runs A then B (`impact run`, N_p = 50 at 150 m/s,
# no checkpoints) and prints particle-steps per second from result.json, the phase times, and
# the SHA-256 of final.dump (equal hashes: bit-identical trajectories). Medians and their ratio
# at the end.
#
#   results/bench/impact_run_ab.sh A_BIN B_BIN TARGET.dump [ROUNDS] [STEPS] [THREADS]
#   e.g. results/bench/impact_run_ab.sh /tmp/impact-old target/release/impact \
#            results/cache/targets/<hash>.dump 5 1000 1
set -euo pipefail
a=${1:?usage: impact_run_ab.sh A_BIN B_BIN TARGET.dump [ROUNDS] [STEPS] [THREADS]}
b=${2:?B_BIN}
target=${3:?TARGET.dump}
rounds=${4:-5}
steps=${5:-1000}
threads=${6:-1}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "# impact_run_ab: A $a vs B $b; target $target; $rounds rounds of $steps steps, $threads thread(s)"
echo "# date: $(date -u +%FT%TZ); $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)); load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
for r in $(seq 1 "$rounds"); do
  for which in A B; do
    bin=$a; [ "$which" = B ] && bin=$b
    out="$work/$which-$r"
    "$bin" run --target "$target" --np 50 --v 150 --steps "$steps" --checkpoint-every 0 --threads "$threads" --out "$out" 2>/dev/null
    python3 - "$out" "$which" "$r" <<'PY'
import hashlib, json, sys
out, which, r = sys.argv[1:]
run = json.load(open(out + "/result.json"))["run"]
h = hashlib.sha256(open(out + "/final.dump", "rb").read()).hexdigest()[:16]
phases = " ".join("%s %.2f" % (k, v) for k, v in sorted(run["phase_times_s"].items()))
print("round %s %s %.4e particle-steps/s  wall %.2f s  [%s]  final.dump %s" % (r, which, run["particle_steps_per_s"], run["wall_s"], phases, h))
PY
  done
done | tee "$work/log"
python3 - "$work/log" <<'PY'
import statistics, sys
rates = {"A": [], "B": []}
for line in open(sys.argv[1]):
    f = line.split()
    rates[f[2]].append(float(f[3]))
ma, mb = statistics.median(rates["A"]), statistics.median(rates["B"])
paired = sorted(b / a for a, b in zip(rates["A"], rates["B"]))
print("# median A %.4e, B %.4e particle-steps/s: B/A %.3f; per round B/A: %s" % (ma, mb, mb / ma, " ".join("%.3f" % p for p in paired)))
PY
echo "# load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
