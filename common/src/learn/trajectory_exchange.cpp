#include "sigmad/learn/trajectory_exchange.h"

#include <numeric>

namespace sigmad {

std::vector<std::size_t> LocalExchange::Share(
    std::span<const std::size_t> poses) const {
  std::vector<std::size_t> all(poses.size());
  std::iota(all.begin(), all.end(), std::size_t{0});
  return all;
}

void LocalExchange::Gather(std::span<const std::size_t> /*share*/,
                           std::vector<TrajectoryRecord>& /*records*/,
                           std::exception_ptr error) {
  if (error) std::rethrow_exception(error);
}

}  // namespace sigmad
