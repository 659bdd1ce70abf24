#!/usr/bin/env bash
# Re-measures, on the grid as it stands, every lead of REPORT.md that reads the finished jobs alone
# (no simulation): the texts in orchestrator/src/report/causes.rs quote these logs' numbers "at N of
# 128 jobs", and when the grid has moved on they are re-read from here (issue 9: the report says
# why ours differs with the numbers of the study it reports).
#
#   results/bench/refresh_leads.sh [DB] [REPORT_DIR] [OUT_DIR]
#   defaults: results/paper.sqlite results/paper results/bench (paths from the repository root,
#   where the script runs wherever it is called from)
#
# Runs on a consistent copy of the database (sqlite3 .backup), so the grid may keep running.
# Regenerate the report on DB first (`sweep report --db DB --out REPORT_DIR`): the size exponents
# read its results.csv, and the spectrum tail the fitted U that it stores in the database; a report
# of fewer finished jobs than the database holds is refused (exit 2). Each
# log is written whole to OUT_DIR/<name>-<UTC date>-<N>jobs.log, never half: a script that fails
# leaves its earlier log alone and the run exits non-zero after trying the rest.
set -uo pipefail
db=${1:-results/paper.sqlite}
report=${2:-results/paper}
out=${3:-results/bench}
cd "$(dirname "$0")/../.." || exit 2
for f in "$db" "$report/results.csv" "$report/archive/index.jsonl"; do
  [ -e "$f" ] || { echo "refresh_leads: $f not found" >&2; exit 2; }
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sqlite3 "$db" ".backup $work/snapshot.sqlite" || { echo "refresh_leads: cannot copy $db" >&2; exit 2; }
snap=$work/snapshot.sqlite
done_jobs=$(sqlite3 "$snap" "select count(*) from jobs where state = 'done'")
all_jobs=$(sqlite3 "$snap" "select count(*) from jobs")
csv_jobs=$(grep -c ',done,' "$report/results.csv")
if [ "$csv_jobs" != "$done_jobs" ]; then
  echo "refresh_leads: $report/results.csv has $csv_jobs finished jobs, $db $done_jobs: regenerate the report first (sweep report --db $db --out $report)" >&2
  exit 2
fi
day=$(date -u +%F)
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
status=0

# name | command (run from the repository root; $snap is the database copy)
leads=(
  "aspect-by-size|python3 results/bench/aspect_by_size.py $snap"
  "size-exponents|python3 results/bench/size_exponents.py $report/results.csv"
  "spectrum-tail|python3 results/bench/spectrum_tail.py $snap"
  "spectrum-fit-method|python3 results/bench/spectrum_fit_method.py $snap"
  "yield-exponent|python3 results/bench/yield_exponent.py $report/archive"
  "yield-frame|python3 results/bench/yield_frame.py $report/archive"
  "origin-offset|python3 results/bench/origin_offset.py $snap paper"
  "forecast-loo|python3 results/bench/forecast_loo.py $snap paper"
)
for entry in "${leads[@]}"; do
  name=${entry%%|*}
  cmd=${entry#*|}
  log="$out/$name-$day-${done_jobs}jobs.log"
  {
    echo "# $day $(date -u +%H:%M) UTC: $db at $done_jobs of $all_jobs jobs (the report regenerated at the same), commit $commit; no simulation"
    echo "# command: results/bench/refresh_leads.sh $db $report $out, which ran"
    echo "#   ${cmd//$snap/$db}"
  } > "$work/$name.log"
  # The scripts that print their own command name the copy: name the database instead.
  if $cmd > "$work/$name.out" 2> "$work/$name.err"; then
    sed "s|$snap|$db|g" "$work/$name.out" >> "$work/$name.log"
    mv "$work/$name.log" "$log"
    echo "refresh_leads: $log"
  else
    echo "refresh_leads: $name failed: $(tail -1 "$work/$name.err")" >&2
    status=1
  fi
done
exit $status
