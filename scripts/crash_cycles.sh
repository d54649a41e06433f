#!/usr/bin/env bash
# kill -9 / restart cycles of sigmad under `sigmactl load` (issue 6's
# acceptance): every cycle starts the daemon on the same data directory,
# checks that each session of the previous cycle holds at least the poses
# `sigmactl load --ack-log` saw acknowledged, starts a new load, and kills
# the daemon with SIGKILL in the middle of it. Prints the throughput of each
# load and the totals; exits 1 if an acknowledged pose was ever missing.
#
#   scripts/crash_cycles.sh [--fsync always|batch|interval|none] [--cycles 20]
#                           [--sessions 32] [--steps 2000] [--build build]
#
# The kill comes 0.4 to 1.2 s into the load, so a load must last longer:
# 32 x 2000 updates take ~4 s at 16,000/s (a load of 32 x 400 used to end
# before the kill once the daemon served that fast).
set -euo pipefail
cd "$(dirname "$0")/.."

fsync=batch cycles=20 sessions=32 steps=2000 build=build
while [[ $# -gt 0 ]]; do
  case "$1" in
    --fsync) fsync="$2"; shift 2 ;;
    --cycles) cycles="$2"; shift 2 ;;
    --sessions) sessions="$2"; shift 2 ;;
    --steps) steps="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done

sigmad="$build/bin/sigmad"
sigmactl="$build/bin/sigmactl"
work="$(mktemp -d)"
trap 'kill -9 "${daemon_pid:-0}" 2>/dev/null || true; rm -rf "$work"' EXIT

start_daemon() {
  rm -f "$work/port"
  "$sigmad" --listen 127.0.0.1:0 --port-file "$work/port" \
    --data-dir "$work/data" --fsync "$fsync" --log-level info \
    2>> "$work/sigmad.log" &
  daemon_pid=$!
  for _ in $(seq 200); do
    [[ -s "$work/port" ]] && break
    sleep 0.05
  done
  [[ -s "$work/port" ]] || { echo "sigmad did not start" >&2; exit 1; }
  addr="127.0.0.1:$(cat "$work/port")"
}

# Poses each session holds now, as "<session> <poses>" lines.
session_poses() {
  "$sigmactl" sessions --addr "$addr" --json |
    python3 -c 'import json, sys
for s in json.load(sys.stdin)["sessions"]:
    print(s["session"], s["poses"])'
}

lost=0 acknowledged=0 cycle_runs=0
for cycle in $(seq 0 "$cycles"); do
  start_daemon
  if [[ -s "$work/acks" ]]; then
    session_poses > "$work/now"
    read -r checked missing < <(python3 - "$work/acks" "$work/now" <<'PY'
import sys
acked = dict(l.split() for l in open(sys.argv[1]))
now = dict(l.split() for l in open(sys.argv[2]))
missing = sum(max(0, int(n) - int(now.get(s, 0))) for s, n in acked.items())
print(sum(int(n) for n in acked.values()), missing)
PY
)
    acknowledged=$((acknowledged + checked))
    lost=$((lost + missing))
    echo "cycle $cycle: restart holds every acknowledged pose of the last" \
         "load? $([[ $missing -eq 0 ]] && echo yes || echo "NO: $missing missing")" \
         "($checked acknowledged)"
  fi
  [[ $cycle -eq $cycles ]] && break
  rm -f "$work/acks"
  "$sigmactl" load --addr "$addr" --sessions "$sessions" --steps "$steps" \
    --connections 4 --pipeline 8 --keep-sessions --seed "$cycle" \
    --ack-log "$work/acks" --format csv > "$work/load.csv" 2>/dev/null &
  load_pid=$!
  sleep "$(python3 -c 'import random; print(random.uniform(0.4, 1.2))')"
  kill -9 "$daemon_pid"
  wait "$daemon_pid" 2>/dev/null || true
  wait "$load_pid" 2>/dev/null || true
  cycle_runs=$((cycle_runs + 1))
  python3 - "$work/load.csv" "$cycle" <<'PY' || true
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
if rows:
    r = rows[-1]
    print(f"cycle {sys.argv[2]}: killed after {r['requests']} acknowledged "
          f"updates, {float(r['requests_per_s']):.0f} updates/s, "
          f"p50 {float(r['p50_ms']):.2f} ms, p99 {float(r['p99_ms']):.2f} ms")
else:
    print(f"cycle {sys.argv[2]}: killed before the load reported")
PY
done
kill "$daemon_pid" 2>/dev/null || true
wait "$daemon_pid" 2>/dev/null || true
echo "fsync=$fsync: $cycle_runs kill -9 cycles, $acknowledged acknowledged" \
     "poses checked after restarts, $lost missing"
grep -o 'recovered [0-9]* sessions ([0-9]* poses).* in [0-9.]* s' \
  "$work/sigmad.log" | tail -n 1 | sed 's/^/last restart: /' || true
[[ $lost -eq 0 ]]
