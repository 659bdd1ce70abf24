#!/usr/bin/env bash
# A/B throughput of the step pipeline: the engine of commit BASE against the working tree, in
# one run, alternating, so machine noise hits both alike (issue 2). Both binaries use this
# tree's bench driver (engine/src/bin/bench_step.rs), so they run the same scene and print the
# same digest when their trajectories are bit-identical.
#
#   results/bench/bench_step_ab.sh BASE [ROUNDS] [bench-step options...]
#   e.g. results/bench/bench_step_ab.sh 7fff0c6 2 --steps 1000 --repeat 3 --threads 1,2
set -euo pipefail
base=${1:?usage: bench_step_ab.sh BASE [ROUNDS] [bench-step options]}
rounds=${2:-2}
shift $(( $# >= 2 ? 2 : 1 ))
root=$(git rev-parse --show-toplevel)
work=$(mktemp -d)
trap 'git -C "$root" worktree remove --force "$work/base" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
git -C "$root" worktree add --detach "$work/base" "$base" >/dev/null
cp "$root/engine/src/bin/bench_step.rs" "$work/base/engine/src/bin/bench_step.rs"
(cd "$work/base" && cargo build --release -q -p engine --bin bench-step)
(cd "$root" && cargo build --release -q -p engine --bin bench-step)
cp "$work/base/target/release/bench-step" "$work/bench-base"
cp "$root/target/release/bench-step" "$work/bench-new"
echo "# bench_step_ab: base $(git -C "$root" rev-parse --short "$base") vs working tree of $(git -C "$root" rev-parse --short HEAD)$(git -C "$root" diff --quiet || echo ' (modified)'); options: $*"
echo "# date: $(date -u +%FT%TZ); $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)); load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
for r in $(seq 1 "$rounds"); do
  for which in base new; do
    echo "## round $r: $which"
    "$work/bench-$which" "$@" | grep -v '^# LAMMPS'
  done
done
echo "# load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
