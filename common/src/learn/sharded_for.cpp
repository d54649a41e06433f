#include "sigmad/learn/sharded_for.h"

#include <vector>

namespace sigmad {

void ShardedFor(TrajectoryExchange* exchange, std::span<const Trajectory> set,
                ThreadPool& pool, const ShardedTasks& tasks) {
  const std::size_t per = static_cast<std::size_t>(tasks.per);
  if (exchange == nullptr || exchange->processes() == 1) {
    pool.ParallelFor(set.size() * per, [&](std::size_t index, int worker) {
      tasks.run(index / per, static_cast<int>(index % per), worker);
    });
    return;
  }
  std::vector<std::size_t> poses(set.size());
  for (std::size_t j = 0; j < set.size(); ++j) poses[j] = set[j].num_steps();
  const std::vector<std::size_t> share = exchange->Share(poses);
  std::vector<TrajectoryRecord> records(set.size());
  std::exception_ptr error;
  try {
    pool.ParallelFor(share.size() * per, [&](std::size_t index, int worker) {
      tasks.run(share[index / per], static_cast<int>(index % per), worker);
    });
    for (std::size_t j : share) {
      RecordWriter out(&records[j]);
      tasks.pack(j, out);
    }
  } catch (...) {
    error = std::current_exception();
  }
  exchange->Gather(share, records, error);
  std::size_t next = 0;
  for (std::size_t j = 0; j < set.size(); ++j) {
    if (next < share.size() && share[next] == j) {
      ++next;
      continue;
    }
    RecordReader in(records[j]);
    tasks.unpack(j, in);
  }
}

}  // namespace sigmad
