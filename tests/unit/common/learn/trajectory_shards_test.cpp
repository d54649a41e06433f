#include "sigmad/learn/trajectory_shards.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "sigmad/error.h"

namespace sigmad {
namespace {

std::vector<std::size_t> Loads(const std::vector<std::size_t>& poses,
                               const std::vector<int>& owner, int processes) {
  std::vector<std::size_t> load(processes, 0);
  for (std::size_t j = 0; j < poses.size(); ++j) load[owner[j]] += poses[j];
  return load;
}

TEST(ShardByPoses, BalancesByPoseCountNotByFileOrder) {
  // One long trajectory first: file order would give it a neighbour.
  const std::vector<std::size_t> poses = {900, 300, 300, 300, 100, 100, 100};
  const std::vector<int> owner = ShardByPoses(poses, 2);
  EXPECT_EQ(Loads(poses, owner, 2), (std::vector<std::size_t>{1100, 1000}));
  EXPECT_EQ(ShareOf(owner, 0), (std::vector<std::size_t>{0, 4, 6}));
  EXPECT_EQ(ShareOf(owner, 1), (std::vector<std::size_t>{1, 2, 3, 5}));
}

TEST(ShardByPoses, LargestShareIsWithinOneTrajectoryOfTheMean) {
  std::vector<std::size_t> poses;
  for (std::size_t j = 0; j < 57; ++j) poses.push_back(200 + (j * 37) % 400);
  for (int processes : {1, 2, 3, 5, 8}) {
    const std::vector<std::size_t> load =
        Loads(poses, ShardByPoses(poses, processes), processes);
    const double mean =
        std::accumulate(load.begin(), load.end(), 0.0) / processes;
    EXPECT_LE(*std::max_element(load.begin(), load.end()),
              mean + *std::max_element(poses.begin(), poses.end()))
        << processes;
  }
}

TEST(ShardByPoses, IsDeterministicAndCoversEveryTrajectoryOnce) {
  const std::vector<std::size_t> poses = {5, 5, 5, 5, 5};
  const std::vector<int> owner = ShardByPoses(poses, 3);
  EXPECT_EQ(owner, ShardByPoses(poses, 3));
  // Ties go to the lower index and the lower process.
  EXPECT_EQ(owner, (std::vector<int>{0, 1, 2, 0, 1}));
  std::size_t covered = 0;
  for (int p = 0; p < 3; ++p) covered += ShareOf(owner, p).size();
  EXPECT_EQ(covered, poses.size());
}

TEST(ShardByPoses, MoreProcessesThanTrajectoriesLeavesSomeIdle) {
  const std::vector<int> owner =
      ShardByPoses(std::vector<std::size_t>{7, 9}, 4);
  EXPECT_EQ(owner, (std::vector<int>{1, 0}));
  EXPECT_TRUE(ShareOf(owner, 3).empty());
  EXPECT_THROW(ShardByPoses(std::vector<std::size_t>{1}, 0),
               InvalidArgumentError);
}

}  // namespace
}  // namespace sigmad
