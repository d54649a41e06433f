// Which process replays which trajectory: trajectories balanced by pose
// count (the replay's cost is about linear in it), deterministic and
// independent of the order of the file. Longest first, each to the process
// with the fewest poses so far (ties: the longer trajectory first, then the
// lower index; the lower process), the greedy LPT rule: the largest share is
// within one trajectory of the mean.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace sigmad {

// owner[j] in [0, processes) for each trajectory j with poses[j] poses.
// Throws InvalidArgumentError if processes < 1.
std::vector<int> ShardByPoses(std::span<const std::size_t> poses,
                              int processes);

// The indices, ascending, that `owner` gives to `process`.
std::vector<std::size_t> ShareOf(std::span<const int> owner, int process);

}  // namespace sigmad
