#!/usr/bin/env bash
# The main job, from a fresh machine: install, build, generate d1 training
# and test trajectories, learn the sigmas with the smoother in the loop,
# and print them beside the generating ones with the test accuracy.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
out=${SIGMAD_OUT:-out}
mkdir -p "$out"
sigmactl=build/bin/sigmactl
"$sigmactl" generate --preset d1 --trajectories 5 --steps 100 --seed 1 \
  --out "$out/d1_train.json"
"$sigmactl" generate --preset d1 --trajectories 20 --steps 300 --seed 2 \
  --out "$out/d1_test.json"
"$sigmactl" learn --train "$out/d1_train.json" --test "$out/d1_test.json" \
  --method fd --out "$out/d1_model.json"
echo "accuracy of the generating (oracle) sigmas on the same test set:"
"$sigmactl" eval --data "$out/d1_test.json" --model true
