#include "sigmad/solve/fixed_lag_smoother.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "sigmad/data/nav2d.h"
#include "sigmad/error.h"
#include "sigmad/solve/batch_solver.h"
#include "sigmad/solve/trajectory_replay.h"

namespace sigmad {
namespace {

Trajectory D1(int steps, unsigned seed) {
  Nav2dOptions options = Nav2dOptions::Preset("d1");
  options.steps = steps;
  options.seed = seed;
  return GenerateNav2d(options).trajectories[0];
}

// Step t of `traj` into `smoother`, the guess predicted from the previous
// estimate, as a session does.
template <typename Smoother, typename EstimateFn>
void Step(const Trajectory& traj, std::size_t t, Smoother& smoother,
          EstimateFn estimate) {
  std::optional<SE2> previous;
  if (t > 0) previous = estimate(t - 1);
  Values values;
  values.Insert(
      t, PredictPose(traj.StepFactors(t), t, previous ? &*previous : nullptr));
  smoother.Update(traj.StepFactors(t), values);
}

double Difference(const SE2& a, const SE2& b) {
  return a.LocalCoordinates(b).lpNorm<Eigen::Infinity>();
}

TEST(FixedLagSmootherTest, KeepsTheWindowAndMatchesTheFullSmootherThere) {
  const Trajectory traj = D1(400, 11);
  Isam2 full;
  FixedLagSmoother lagged({}, {.lag = 60});
  std::size_t largest = 0;
  for (std::size_t t = 0; t < traj.num_steps(); ++t) {
    Step(traj, t, full, [&](Key k) { return full.Estimate(k); });
    Step(traj, t, lagged, [&](Key k) { return lagged.window().Estimate(k); });
    largest = std::max(largest, lagged.window().size());
  }
  // At most lag + batch poses (batch = lag / 4) were ever held.
  EXPECT_LE(largest, 60u + 15u);
  EXPECT_GE(lagged.window().size(), 60u);
  EXPECT_EQ(lagged.first_kept() + lagged.window().size(), 400u);
  EXPECT_EQ(lagged.marginalized_poses(), lagged.first_kept());
  EXPECT_GT(lagged.marginalizations(), 15u);
  // The kept window's prior plus its own factors.
  EXPECT_EQ(lagged.window().factors().front().type, FactorType::kPrior);
  EXPECT_EQ(lagged.window().factors().front().keys[0], lagged.first_kept());
  // The kept window is as close to the batch optimum of the whole graph as
  // the full smoother is (iSAM2's own lazy relinearization leaves both
  // ~3e-3 from it here), and near the full smoother's estimate.
  FactorGraph graph;
  for (const Factor& f : traj.factors()) graph.Add(f);
  Values optimum = full.Estimate();
  SolveBatch(graph, &optimum);
  double lagged_error = 0.0, full_error = 0.0, apart = 0.0;
  for (Key k = lagged.first_kept(); k < 400; ++k) {
    const SE2 a = lagged.window().Estimate(k);
    const SE2 b = full.Estimate(k);
    lagged_error = std::max(lagged_error, Difference(a, optimum.At(k)));
    full_error = std::max(full_error, Difference(b, optimum.At(k)));
    apart = std::max(apart, Difference(a, b));
  }
  EXPECT_LE(lagged_error, 1.1 * full_error + 1e-4);
  EXPECT_LT(apart, 1e-2);  // d1's odometry sigmas: 0.05-0.1
  // The marginal of the oldest kept pose is the full smoother's there.
  const Matrix3 a = lagged.window().MarginalCovariance(lagged.first_kept());
  const Matrix3 b = full.MarginalCovariance(lagged.first_kept());
  EXPECT_LT((a - b).norm(), 0.02 * b.norm());
}

TEST(FixedLagSmootherTest, AFactorOnAMarginalizedPoseChangesNothing) {
  const Trajectory traj = D1(100, 3);
  FixedLagSmoother lagged({}, {.lag = 20, .batch = 5});
  for (std::size_t t = 0; t < traj.num_steps(); ++t) {
    Step(traj, t, lagged, [&](Key k) { return lagged.window().Estimate(k); });
  }
  ASSERT_GT(lagged.first_kept(), 0u);
  const Values before = lagged.window().Estimate();
  const Factor late = Factor::Between(lagged.first_kept() - 1, 99, SE2(),
                                      DiagonalNoise::Isotropic(3, 0.1));
  EXPECT_THROW(lagged.Update(std::span(&late, 1), Values()),
               InvalidArgumentError);
  EXPECT_EQ(lagged.window().size(), before.size());
  EXPECT_EQ(lagged.window().Estimate(99).x(), before.At(99).x());
}

TEST(FixedLagSmootherTest, ALoopClosureInsideTheWindowMovesTheCutBelowIt) {
  const Trajectory traj = D1(120, 5);
  FixedLagSmoother lagged({}, {.lag = 30, .batch = 10});
  for (std::size_t t = 0; t < traj.num_steps(); ++t) {
    Step(traj, t, lagged, [&](Key k) { return lagged.window().Estimate(k); });
    if (t == 60) {
      // A closure from pose 60 back to 40: no cut may separate them.
      ASSERT_LT(lagged.first_kept(), 40u);
      const Factor closure = Factor::Between(
          40, 60,
          lagged.window().Estimate(40).Between(lagged.window().Estimate(60)),
          DiagonalNoise::Isotropic(3, 0.1));
      lagged.Update(std::span(&closure, 1), Values());
    }
    if (t > 60 && t < 85) {
      EXPECT_LE(lagged.first_kept(), 40u) << t;
    }
  }
  EXPECT_GT(lagged.first_kept(), 60u);  // once the closure left the lag
}

TEST(FixedLagSmootherTest, LagZeroIsTheFullSmoother) {
  const Trajectory traj = D1(150, 2);
  Isam2 full;
  FixedLagSmoother plain;
  for (std::size_t t = 0; t < traj.num_steps(); ++t) {
    Step(traj, t, full, [&](Key k) { return full.Estimate(k); });
    Step(traj, t, plain, [&](Key k) { return plain.window().Estimate(k); });
  }
  EXPECT_EQ(plain.first_kept(), 0u);
  for (Key k = 0; k < 150; ++k) {
    EXPECT_EQ(plain.window().Estimate(k).x(), full.Estimate(k).x());
  }
  EXPECT_THROW(FixedLagSmoother({}, {.lag = 1}), InvalidArgumentError);
}

}  // namespace
}  // namespace sigmad
