#!/usr/bin/env bash
# Learning the sigmas of a fleet's logs on a Slurm cluster: one MPI rank per
# task, each replaying its share of the trajectories on its own cores
# (README "Learning on MPI"). Submit from a directory that every node sees:
#
#   sbatch --export=ALL,TRAIN=fleet_train.json,TEST=fleet_test.json \
#     examples/slurm/learn.sbatch
#
# The result is bit-identical to `sigmactl learn` on one machine; only rank
# 0 prints and writes the model.
#SBATCH --job-name=sigmad-learn
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=2
#SBATCH --cpus-per-task=8
#SBATCH --time=02:00:00
#SBATCH --output=sigmad-learn-%j.out
set -euo pipefail

: "${TRAIN:?set TRAIN to the training dataset (sigmactl generate / import)}"
SIGMACTL=${SIGMACTL:-sigmactl}
METHOD=${METHOD:-fd}
ITERATIONS=${ITERATIONS:-50}
OUT=${OUT:-model-${SLURM_JOB_ID}.json}
test_flags=()
[ -n "${TEST:-}" ] && test_flags=(--test "$TEST")

# srun starts the ranks (PMIx); sigmactl sees SLURM_STEP_NUM_TASKS / PMIX_RANK
# and joins the MPI job. Each rank gets --cpus-per-task worker threads. On a
# cluster without PMIx in Slurm, use: mpirun "$SIGMACTL" learn ...
srun --mpi=pmix --cpu-bind=cores \
  "$SIGMACTL" learn --train "$TRAIN" "${test_flags[@]}" \
  --method "$METHOD" --iterations "$ITERATIONS" \
  --threads "$SLURM_CPUS_PER_TASK" --json --out "$OUT"
