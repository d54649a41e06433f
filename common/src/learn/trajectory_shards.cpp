#include "sigmad/learn/trajectory_shards.h"

#include <algorithm>
#include <numeric>

#include "sigmad/error.h"

namespace sigmad {

std::vector<int> ShardByPoses(std::span<const std::size_t> poses,
                              int processes) {
  if (processes < 1) {
    throw InvalidArgumentError("sharding needs at least one process");
  }
  std::vector<std::size_t> order(poses.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(
      order.begin(), order.end(),
      [&](std::size_t a, std::size_t b) { return poses[a] > poses[b]; });
  std::vector<std::size_t> load(static_cast<std::size_t>(processes), 0);
  std::vector<int> owner(poses.size(), 0);
  for (std::size_t j : order) {
    const auto lightest = std::min_element(load.begin(), load.end());
    owner[j] = static_cast<int>(lightest - load.begin());
    *lightest += poses[j];
  }
  return owner;
}

std::vector<std::size_t> ShareOf(std::span<const int> owner, int process) {
  std::vector<std::size_t> share;
  for (std::size_t j = 0; j < owner.size(); ++j) {
    if (owner[j] == process) share.push_back(j);
  }
  return share;
}

}  // namespace sigmad
