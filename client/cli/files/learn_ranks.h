// The processes `sigmactl learn --train` runs on: this one alone, or, when
// mpirun or srun started it and sigmactl was built with SIGMAD_WITH_MPI,
// one rank of an MPI job that shares the trajectories (README "Learning on
// MPI"). MPI is initialized only then: a plain run is exactly as before.
#pragma once

#include <functional>

#include "sigmad/learn/trajectory_exchange.h"

namespace sigmad::cli {

// True if the environment says mpirun or srun started this process
// (OMPI_COMM_WORLD_SIZE, PMI_SIZE, PMIX_RANK, SLURM_STEP_NUM_TASKS).
bool LaunchedByMpi();

// Worker threads when --threads is not given: the cores divided by the
// ranks on this machine (OMPI_COMM_WORLD_LOCAL_SIZE, SLURM_CPUS_PER_TASK).
int DefaultThreads();

// What the gathers cost so far (TrajectoryExchange::Gather).
struct ExchangeStats {
  int gathers = 0;
  double wait_s = 0.0;      // for the slowest rank to arrive
  double exchange_s = 0.0;  // moving the records
};

struct RankContext {
  TrajectoryExchange& exchange;
  int rank = 0;  // 0 writes output, progress and files
  int ranks = 1;
  std::function<ExchangeStats()> stats;  // zeros for one process
};

// Runs `body` on this process (a LocalExchange) or as a rank of the MPI
// job. A failure every rank shares (thrown by a gather) reaches rank 0's
// caller and makes the others return 1 silently; a failure of one rank alone
// prints that rank's message and aborts the job (MPI_Abort), so no rank
// waits forever. Throws InvalidArgumentError if launched by mpirun with more
// than one process but built without MPI.
int RunOnRanks(const std::function<int(const RankContext&)>& body);

}  // namespace sigmad::cli
