#include "cli/files/learn_ranks.h"

#include <algorithm>
#include <cstdlib>
#include <thread>

#include "sigmad/error.h"
#ifdef SIGMAD_WITH_MPI
#include "cli/files/mpi_exchange.h"
#endif

namespace sigmad::cli {
namespace {

int EnvInt(const char* name) {
  const char* value = std::getenv(name);
  return value ? std::atoi(value) : 0;
}

#ifdef SIGMAD_WITH_MPI
int RunAsRank(const std::function<int(const RankContext&)>& body) {
  MpiExchange mpi;
  const RankContext context{mpi, mpi.rank(), mpi.processes(), [&mpi] {
                              return ExchangeStats{mpi.gathers(),
                                                   mpi.wait_seconds(),
                                                   mpi.exchange_seconds()};
                            }};
  try {
    return body(context);
  } catch (const std::exception& e) {
    if (!mpi.Collective(std::current_exception())) mpi.Abort(e.what());
    if (mpi.rank() == 0) throw;
    // Rank 0 prints the failure and exits with it; a non-zero exit here
    // would have mpirun kill rank 0 before it printed.
    return 0;
  }
}
#endif

}  // namespace

bool LaunchedByMpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK",
                           "SLURM_STEP_NUM_TASKS"}) {
    if (std::getenv(name) != nullptr) return true;
  }
  return false;
}

int DefaultThreads() {
  const int cores =
      std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  if (const int per_task = EnvInt("SLURM_CPUS_PER_TASK"); per_task > 0) {
    return per_task;
  }
  const int local = std::max(1, EnvInt("OMPI_COMM_WORLD_LOCAL_SIZE"));
  return std::max(1, cores / local);
}

int RunOnRanks(const std::function<int(const RankContext&)>& body) {
#ifdef SIGMAD_WITH_MPI
  if (LaunchedByMpi()) return RunAsRank(body);
#else
  if (LaunchedByMpi() &&
      std::max(EnvInt("OMPI_COMM_WORLD_SIZE"), EnvInt("PMI_SIZE")) > 1) {
    throw InvalidArgumentError(
        "started by mpirun/srun with several processes, but this sigmactl "
        "was built without MPI (SIGMAD_WITH_MPI=OFF): each would learn "
        "alone");
  }
#endif
  LocalExchange local;
  return body(RankContext{local, 0, 1, [] { return ExchangeStats{}; }});
}

}  // namespace sigmad::cli
