#!/usr/bin/env bash
# Stop exactly the daemons that scripts/slurm/start.sh started, by the PIDs it recorded in
# $SLURM_STATE_DIR (default /tmp/impact-slurm): slurmd, slurmctld, munged. Nothing else is
# signalled. Safe to run twice (or with nothing running).
#
#   scripts/slurm/stop.sh            # cancel this cluster's jobs, stop its daemons, keep logs
#   scripts/slurm/stop.sh --purge    # ... and remove $SLURM_STATE_DIR
#   scripts/slurm/stop.sh --no-cancel  # do not scancel jobs first
#
# Jobs: slurmstepd processes of running jobs survive a stopped slurmd, so by default the
# jobs of THIS cluster (SLURM_CONF of the state dir) are cancelled first and waited for.
set -uo pipefail
STATE=${SLURM_STATE_DIR:-/tmp/impact-slurm}
PURGE=0; CANCEL=1
for a in "$@"; do
  case "$a" in
    --purge) PURGE=1;;
    --no-cancel) CANCEL=0;;
    *) echo "usage: $0 [--purge] [--no-cancel]" >&2; exit 2;;
  esac
done
export PATH=$PATH:/usr/sbin:/sbin
log() { echo "[slurm/stop] $*" >&2; }

# pid_of NAME: recorded PID if it is alive and really NAME (guards against PID reuse)
pid_of() {
  local f="$STATE/$1.pid" pid
  [ -s "$f" ] || return 1
  pid=$(tr -dc 0-9 < "$f"); [ -n "$pid" ] || return 1
  kill -0 "$pid" 2>/dev/null || return 1
  [ "$(cat /proc/"$pid"/comm 2>/dev/null)" = "$1" ] || return 1
  echo "$pid"
}

if [ "$CANCEL" = 1 ] && [ -s "$STATE/slurm.conf" ] && pid_of slurmctld >/dev/null; then
  export SLURM_CONF="$STATE/slurm.conf"
  jobs=$(squeue -h -o '%A' 2>/dev/null | sort -u | tr '\n' ' ')
  if [ -n "${jobs// /}" ]; then
    log "cancelling jobs of this cluster: $jobs"
    # shellcheck disable=SC2086
    scancel $jobs 2>/dev/null
    for _ in $(seq 150); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.2; done
  fi
fi

stopped=0
# Order: compute daemon, controller, then auth (the others need munge to shut down cleanly).
for d in slurmd slurmctld munged; do
  if pid=$(pid_of "$d"); then
    kill -TERM "$pid"
    for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "$pid" 2>/dev/null; then
      kill -KILL "$pid"; log "killed $d ($pid) with SIGKILL"
    else
      log "stopped $d ($pid)"
    fi
    stopped=$((stopped+1))
  fi
  rm -f "$STATE/$d.pid"
done
[ "$stopped" = 0 ] && log "nothing running from $STATE"
if [ "$PURGE" = 1 ] && [ -d "$STATE" ]; then rm -rf "$STATE"; log "removed $STATE"; fi
exit 0
