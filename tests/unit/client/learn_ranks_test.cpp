#include "cli/files/learn_ranks.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <thread>

namespace sigmad::cli {
namespace {

// Without what mpirun and srun set, for each test.
class LearnRanks : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* name :
         {"OMPI_COMM_WORLD_SIZE", "OMPI_COMM_WORLD_LOCAL_SIZE", "PMI_SIZE",
          "PMIX_RANK", "SLURM_STEP_NUM_TASKS", "SLURM_CPUS_PER_TASK"}) {
      ::unsetenv(name);
    }
  }
  void TearDown() override { SetUp(); }
};

TEST_F(LearnRanks, APlainRunIsOneProcessThatOwnsEveryTrajectory) {
  EXPECT_FALSE(LaunchedByMpi());
  const int status = RunOnRanks([](const RankContext& ranks) {
    EXPECT_EQ(ranks.rank, 0);
    EXPECT_EQ(ranks.ranks, 1);
    EXPECT_EQ(ranks.exchange.processes(), 1);
    const std::vector<std::size_t> poses = {3, 9, 1};
    EXPECT_EQ(ranks.exchange.Share(poses), (std::vector<std::size_t>{0, 1, 2}));
    EXPECT_EQ(ranks.stats().gathers, 0);
    return 7;
  });
  EXPECT_EQ(status, 7);
}

TEST_F(LearnRanks, MpirunAndSrunAreRecognizedByTheirEnvironment) {
  ::setenv("SLURM_STEP_NUM_TASKS", "4", 1);
  EXPECT_TRUE(LaunchedByMpi());
  ::unsetenv("SLURM_STEP_NUM_TASKS");
  ::setenv("OMPI_COMM_WORLD_SIZE", "1", 1);
  EXPECT_TRUE(LaunchedByMpi());
}

TEST_F(LearnRanks, DefaultThreadsShareTheCoresAmongLocalRanks) {
  const int cores =
      std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  EXPECT_EQ(DefaultThreads(), cores);
  ::setenv("OMPI_COMM_WORLD_LOCAL_SIZE", "1000", 1);
  EXPECT_EQ(DefaultThreads(), 1);
  ::setenv("SLURM_CPUS_PER_TASK", "6", 1);
  EXPECT_EQ(DefaultThreads(), 6);
}

}  // namespace
}  // namespace sigmad::cli
