// The seam between the learner and the processes it runs on (DESIGN.md §4;
// README "Learning on MPI"). The loss, the gradient and the Gauss-Newton
// pieces are sums over trajectories, reduced in trajectory order: a process
// replays only its share of the trajectories and the exchange hands every
// process the results of all, so that each reduces the same numbers in the
// same order and gets the same bits whatever the number of processes.
//
// The engine knows no transport: one process (LocalExchange) owns every
// trajectory and exchanges nothing; the CLI's MPI implementation spreads the
// trajectories over the ranks of a job. Passed in, never global.
#pragma once

#include <cstddef>
#include <exception>
#include <span>
#include <vector>

namespace sigmad {

// One trajectory's results as doubles (PackedRecord writes and reads them).
using TrajectoryRecord = std::vector<double>;

class TrajectoryExchange {
 public:
  virtual ~TrajectoryExchange() = default;

  // Number of processes sharing the work (1: nothing is exchanged).
  virtual int processes() const = 0;

  // The indices, ascending, of the trajectories this process replays, of a
  // set whose trajectories have `poses` poses each. Deterministic: every
  // process computes the same partition of the set.
  virtual std::vector<std::size_t> Share(
      std::span<const std::size_t> poses) const = 0;

  // Collective: every process calls it once per reduction, in the same
  // order. On entry records[j] holds trajectory j's results for each j of
  // `share` (this process's, as Share gave it); on return every record
  // holds them, on every process. `error` is this process's failure (null if
  // none): if any process failed, every process throws the failure of the
  // lowest such process (as an Error of the same code and message) instead.
  virtual void Gather(std::span<const std::size_t> share,
                      std::vector<TrajectoryRecord>& records,
                      std::exception_ptr error) = 0;
};

// The single process: owns every trajectory, gathers nothing.
class LocalExchange final : public TrajectoryExchange {
 public:
  int processes() const override { return 1; }
  std::vector<std::size_t> Share(
      std::span<const std::size_t> poses) const override;
  void Gather(std::span<const std::size_t> share,
              std::vector<TrajectoryRecord>& records,
              std::exception_ptr error) override;
};

}  // namespace sigmad
