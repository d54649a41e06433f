#!/usr/bin/env bash
# Time per learning iteration on one machine: 1 rank x 2 threads against
# 2 ranks x 1 thread (mpirun), and the reduce's share (README "Learning on
# MPI"). A benchmark, not a test: this machine is shared, so it repeats each
# configuration and reports medians.
#
#   scripts/mpi_scaling.sh [--sigmactl PATH] [--trajectories 200]
#       [--poses 500] [--method fd] [--iterations 3] [--repeats 3]
#
# The dataset is generated (sigmactl generate --preset d1) into a temporary
# directory and removed afterwards.
set -euo pipefail

sigmactl=build/bin/sigmactl
trajectories=200
poses=500
method=fd
iterations=3
repeats=3
while [ $# -gt 0 ]; do
  case "$1" in
    --sigmactl) sigmactl=$2; shift 2 ;;
    --trajectories) trajectories=$2; shift 2 ;;
    --poses) poses=$2; shift 2 ;;
    --method) method=$2; shift 2 ;;
    --iterations) iterations=$2; shift 2 ;;
    --repeats) repeats=$2; shift 2 ;;
    *) echo "usage: $0 [--sigmactl PATH] [--trajectories N] [--poses T]" \
            "[--method M] [--iterations K] [--repeats R]" >&2; exit 2 ;;
  esac
done

# --bind-to none: mpirun pins 2 ranks to a core each by default, and on a
# machine shared with other work a pinned rank waits for its busy core while
# a thread pool's threads move to the free one (measured here: 1.44x with
# pinning under load 4, against the same load unpinned).
mpirun=(mpirun --oversubscribe --bind-to "${SIGMAD_MPI_BIND:-none}")
[ "$(id -u)" -eq 0 ] && mpirun+=(--allow-run-as-root)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
data=$work/train.json
"$sigmactl" generate --preset d1 -n "$trajectories" -t "$poses" --seed 1 \
  --out "$data" >/dev/null
learn=(learn --train "$data" --method "$method" --iterations "$iterations"
       --json)

# The summary line's median time per iteration, and for MPI the seconds in
# the gathers (waiting for the slowest rank, exchanging) over the whole run.
summary() {
  tail -n 1 "$1" | python3 -c '
import json, sys
s = json.load(sys.stdin)
mpi = s.get("mpi", {})
print(s["time_per_iteration_s"], s["total_s"], s["iterations"],
      mpi.get("wait_s", 0), mpi.get("exchange_s", 0))'
}

median() { sort -g | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}'; }

: >"$work/one.txt"
: >"$work/two.txt"
for r in $(seq "$repeats"); do
  # Alternated, so that a busy spell of the machine hits both.
  "$sigmactl" "${learn[@]}" --threads 2 >"$work/out1"
  summary "$work/out1" >>"$work/one.txt"
  "${mpirun[@]}" -np 2 "$sigmactl" "${learn[@]}" --threads 1 >"$work/out2"
  summary "$work/out2" >>"$work/two.txt"
  echo "repeat $r: 1x2 $(tail -n 1 "$work/one.txt")  2x1 $(tail -n 1 "$work/two.txt")" >&2
done
one=$(cut -d' ' -f1 "$work/one.txt" | median)
two=$(cut -d' ' -f1 "$work/two.txt" | median)
share=$(awk '{print ($5) / $2}' "$work/two.txt" | median)
wait=$(awk '{print ($4) / $2}' "$work/two.txt" | median)
echo "dataset       $trajectories trajectories x $poses poses (d1), $method, $iterations iterations, medians of $repeats"
echo "1 rank  x 2 threads  $one s per iteration"
echo "2 ranks x 1 thread   $two s per iteration  ($(awk -v a="$two" -v b="$one" 'BEGIN {printf "%.3f", a / b}') x)"
echo "reduce (exchange)    $(awk -v s="$share" 'BEGIN {printf "%.2f", 100 * s}')% of the run; waiting for the slower rank $(awk -v s="$wait" 'BEGIN {printf "%.2f", 100 * s}')%"
