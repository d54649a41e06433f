#!/usr/bin/env bash
# The main job, from a fresh machine: install, build, generate a d1 nav2d
# dataset and solve it, printing the accuracy against ground truth.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
out=${SIGMAD_OUT:-out}
mkdir -p "$out"
sigmactl=build/bin/sigmactl
"$sigmactl" generate --preset d1 --trajectories 5 --steps 100 --seed 1 \
  --out "$out/d1_train.json"
"$sigmactl" solve "$out/d1_train.json" --batch
