#!/usr/bin/env bash
# The main job, from a fresh machine: install and build, start the sigmad
# daemon on a loopback port, stream d1 training and test trajectories into
# sessions, learn the sigmas through the daemon with the smoother in the
# loop (progress shown), pull the learned covariances, print them beside the
# generating ones with the test accuracy, plot a test trajectory under the
# learned model, apply the model to the daemon's test sessions, write one's
# estimate with its standard deviations, and stop the daemon.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
out=${SIGMAD_OUT:-out}
mkdir -p "$out"
bin=build/bin

"$bin/sigmactl" generate --preset d1 --trajectories 5 --steps 100 --seed 1 \
  --out "$out/d1_train.json"
"$bin/sigmactl" generate --preset d1 --trajectories 20 --steps 300 --seed 2 \
  --out "$out/d1_test.json"

run_dir=$(mktemp -d)
"$bin/sigmad" --listen 127.0.0.1:0 --port-file "$run_dir/port" \
  --data-dir "$run_dir/data" --log-level warn 2> "$run_dir/sigmad.log" &
daemon=$!
trap 'kill -TERM $daemon 2>/dev/null; wait $daemon 2>/dev/null; rm -rf "$run_dir"' EXIT
for _ in $(seq 100); do [ -s "$run_dir/port" ] && break; sleep 0.1; done
export SIGMAD_ADDR="127.0.0.1:$(cat "$run_dir/port")"
"$bin/sigmactl" ping

"$bin/sigmactl" stream "$out/d1_train.json" --tag train > /dev/null
"$bin/sigmactl" stream "$out/d1_test.json" --tag test > /dev/null
"$bin/sigmactl" learn --train-tag train --test-tag test --method fd --follow \
  | tee "$out/d1_learn.txt"
job=$(awk '/^job/ {print $2; exit}' "$out/d1_learn.txt")
"$bin/sigmactl" model --job "$job" --out "$out/d1_model.json"
echo "generating sigmas: odom (0.1 0.1 0.1)  gps (1 1 0.1); their accuracy on the same test set:"
"$bin/sigmactl" eval --data "$out/d1_test.json" --model true
"$bin/sigmactl" plot trajectory --data "$out/d1_test.json" \
  --model "$out/d1_model.json" --out "$out/d1_trajectory.svg"
echo "plot: $out/d1_trajectory.svg (ground truth, gps, online and smoothed estimates under the learned model)"
# The learned sigmas on the daemon's test sessions, and one session's
# estimate with its standard deviations.
"$bin/sigmactl" set-model --model "$out/d1_model.json" --tag test > /dev/null
session=$("$bin/sigmactl" sessions --tag test | awk 'NR == 2 {print $1}')
"$bin/sigmactl" estimate "$session" --marginals --out "$out/d1_estimate.csv"
