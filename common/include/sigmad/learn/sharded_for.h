// A parallel loop over trajectories shared by the processes of a
// TrajectoryExchange: each process runs its share on its own thread pool,
// then every process holds every trajectory's results, to be reduced in
// trajectory order as one process would.
#pragma once

#include <cstddef>
#include <functional>
#include <span>

#include "sigmad/data/trajectory.h"
#include "sigmad/learn/packed_record.h"
#include "sigmad/learn/trajectory_exchange.h"
#include "sigmad/util/thread_pool.h"

namespace sigmad {

struct ShardedTasks {
  // Task p in [0, per) of trajectory j, on `worker`.
  std::function<void(std::size_t j, int p, int worker)> run;
  // Trajectory j's results (all of its tasks'), written on the process that
  // ran them and read on the others.
  std::function<void(std::size_t j, RecordWriter& out)> pack;
  std::function<void(std::size_t j, RecordReader& in)> unpack;
  int per = 1;
};

// Runs the tasks of this process's share of `set` on `pool`; with more than
// one process, packs the share's results, gathers and unpacks the others'.
// A null exchange, or one of a single process, runs every task here exactly
// as pool.ParallelFor(set.size() * per) would. A failure on any process is
// thrown on all (TrajectoryExchange::Gather).
void ShardedFor(TrajectoryExchange* exchange, std::span<const Trajectory> set,
                ThreadPool& pool, const ShardedTasks& tasks);

}  // namespace sigmad
