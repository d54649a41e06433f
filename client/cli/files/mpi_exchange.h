// The TrajectoryExchange of an MPI job (sigmactl learn under mpirun or
// srun): the trajectories are shared over the ranks of MPI_COMM_WORLD by
// pose count (ShardByPoses), and Gather is an all-gather of every rank's
// records, so every rank reduces all trajectories in trajectory order and
// holds the same bits. Built with SIGMAD_WITH_MPI only; MPI is used from the
// calling thread alone.
#pragma once

#include <exception>
#include <string>

#include "sigmad/learn/trajectory_exchange.h"

namespace sigmad::cli {

class MpiExchange final : public TrajectoryExchange {
 public:
  // MPI_Init; MPI_Finalize in the destructor. One per process.
  MpiExchange();
  ~MpiExchange() override;
  MpiExchange(const MpiExchange&) = delete;
  MpiExchange& operator=(const MpiExchange&) = delete;

  int rank() const { return rank_; }
  int processes() const override { return size_; }
  std::vector<std::size_t> Share(
      std::span<const std::size_t> poses) const override;
  void Gather(std::span<const std::size_t> share,
              std::vector<TrajectoryRecord>& records,
              std::exception_ptr error) override;

  // True if `error` is the failure the last Gather threw, which every rank
  // threw alike (so no rank waits for another).
  bool Collective(const std::exception_ptr& error) const {
    return error && error == thrown_;
  }
  // Seconds spent in Gather so far: waiting for the slowest rank (a
  // barrier first, sleeping rather than spinning), then exchanging the
  // records.
  double wait_seconds() const { return wait_s_; }
  double exchange_seconds() const { return exchange_s_; }
  int gathers() const { return gathers_; }

  // Prints "sigmactl: error: rank R: message" and ends every rank of the
  // job (MPI_Abort): for a failure the other ranks do not share.
  [[noreturn]] void Abort(const std::string& message) const;

 private:
  // Throws, on every rank, the failure of the lowest rank that failed, if
  // any; `header` holds every rank's (failed, code, key, message size).
  void ThrowFailure(const std::vector<unsigned long long>& header,
                    const std::string& message);

  int rank_ = 0;
  int size_ = 1;
  std::exception_ptr thrown_;
  double wait_s_ = 0.0;
  double exchange_s_ = 0.0;
  int gathers_ = 0;
};

}  // namespace sigmad::cli
