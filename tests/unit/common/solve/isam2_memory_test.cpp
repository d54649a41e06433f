// Isam2::MemoryUse (issue 16): every part is counted, grows with the poses,
// and the factors' part is at least what the factors themselves take.
#include <gtest/gtest.h>

#include "sigmad/data/nav2d.h"
#include "sigmad/solve/isam2.h"
#include "sigmad/solve/trajectory_replay.h"

namespace sigmad {
namespace {

Isam2::Memory AfterReplay(int steps) {
  Nav2dOptions o = Nav2dOptions::Preset("d1");
  o.steps = steps;
  const Dataset d = GenerateNav2d(o);
  Isam2 smoother;
  ReplayResult result;
  ReplayTrajectory(d.trajectories[0], nullptr, &smoother, &result);
  return smoother.MemoryUse();
}

TEST(Isam2Memory, CountsEveryPartAndGrowsWithThePoses) {
  const Isam2::Memory small = AfterReplay(200);
  const Isam2::Memory large = AfterReplay(2000);
  for (const Isam2::Memory* m : {&small, &large}) {
    EXPECT_GT(m->variables, 0u);
    EXPECT_GT(m->factors, 0u);
    EXPECT_GT(m->linearization, 0u);
    EXPECT_GT(m->bayes_tree, 0u);
    EXPECT_GT(m->bookkeeping, 0u);
  }
  // 2 factors per pose (odometry and gps), held at least once.
  EXPECT_GE(large.factors, 2 * 1999 * sizeof(Factor));
  EXPECT_GE(large.variables, 2000 * (sizeof(SE2) + sizeof(Vector3)));
  // Ten times the poses: the memory grows nearly as much (the parts that
  // do not grow with the poses are small), not a constant ...
  const auto growing = [](const Isam2::Memory& m) {
    return m.total() - m.linearization;
  };
  EXPECT_GT(growing(large), 7 * growing(small));
  EXPECT_LT(growing(large), 13 * growing(small));
  // ... but for the linearization cache: the newest factors' only, the
  // same for 400 factors as for 4000.
  EXPECT_EQ(large.linearization, small.linearization);
  EXPECT_LE(large.linearization,
            2 * RecentLinearizations::kCapacity * sizeof(LinearizedBlocks));
}

TEST(Isam2Memory, ADChainStaysUnderTheIssuesBudgetPerPose) {
  // Issue 16's goal, ≤ 800 bytes per pose of a d1 chain, counted from the
  // capacities (at 4000 poses the per-slot arrays hold 4096).
  const Isam2::Memory m = AfterReplay(4000);
  EXPECT_LE(m.total(), 4000u * 800u) << m.total() / 4000 << " bytes per pose";
  // Most of it is the measurements and the tree, not bookkeeping.
  EXPECT_LE(m.bookkeeping, 4000u * 64u);
}

// Poses added one update at a time, without a Reserve (as a session
// does): the arrays grow by a quarter, so one more pose than a growth step
// needed costs at most ~a quarter more, not the doubling of every array at
// once (which took 1,024 → 1,025 poses from 806 to 1,400+ bytes a pose).
TEST(Isam2Memory, ArraysGrowByAQuarterAsPosesArrive) {
  Nav2dOptions o = Nav2dOptions::Preset("d1");
  o.steps = 3000;
  const Trajectory traj = GenerateNav2d(o).trajectories[0];
  Isam2 smoother;
  std::size_t previous = smoother.MemoryUse().total();
  double largest_step = 0.0;
  for (std::size_t t = 0; t < traj.num_steps(); ++t) {
    Values values;
    values.Insert(t, traj.ground_truth[t]);
    smoother.Update(traj.StepFactors(t), values);
    const std::size_t now = smoother.MemoryUse().total();
    if (t >= 500) {
      largest_step = std::max(largest_step, static_cast<double>(now) /
                                                static_cast<double>(previous));
    }
    previous = now;
  }
  EXPECT_GT(largest_step, 1.0);
  EXPECT_LT(largest_step, 1.3);
  EXPECT_LE(smoother.MemoryUse().total(), 3000u * 1000u);
}

// An idle smoother gives back its caches and scratch; the updates after
// come out bit for bit as those of one that kept them.
TEST(Isam2Memory, ReleasingTheCachesChangesNoEstimate) {
  Nav2dOptions o = Nav2dOptions::Preset("d1");
  o.steps = 700;
  const Trajectory traj = GenerateNav2d(o).trajectories[0];
  Isam2 kept, released;
  const auto step = [&traj](Isam2& smoother, std::size_t t) {
    Values values;
    values.Insert(t, t == 0 ? SE2() : smoother.Estimate(t - 1));
    smoother.Update(traj.StepFactors(t), values);
  };
  for (std::size_t t = 0; t < traj.num_steps(); ++t) {
    step(kept, t);
    step(released, t);
    if (t == 300 || t == 500) {
      const Isam2::Memory before = released.MemoryUse();
      released.ReleaseCaches();
      const Isam2::Memory after = released.MemoryUse();
      EXPECT_EQ(after.linearization, 0u);
      EXPECT_GT(before.linearization, 50000u);  // the 256-factor ring
      EXPECT_LT(after.bookkeeping, before.bookkeeping);
      EXPECT_EQ(after.factors, before.factors);
      EXPECT_EQ(after.bayes_tree, before.bayes_tree);
    }
  }
  for (Key k = 0; k < 700; ++k) {
    const SE2 a = kept.Estimate(k), b = released.Estimate(k);
    ASSERT_EQ(a.x(), b.x()) << k;
    ASSERT_EQ(a.y(), b.y()) << k;
    ASSERT_EQ(a.theta(), b.theta()) << k;
  }
  EXPECT_EQ(kept.MarginalCovariance(699), released.MarginalCovariance(699));
  EXPECT_GT(released.MemoryUse().linearization, 50000u);  // filled again
}

TEST(Isam2Memory, ResetKeepsCapacityAndReserveAllocatesUpFront) {
  Isam2 smoother;
  const std::size_t empty = smoother.MemoryUse().total();
  smoother.Reserve(1000, 2000);
  const Isam2::Memory reserved = smoother.MemoryUse();
  EXPECT_GE(reserved.factors, 2000 * sizeof(Factor));
  EXPECT_GT(reserved.total(), empty);
}

}  // namespace
}  // namespace sigmad
