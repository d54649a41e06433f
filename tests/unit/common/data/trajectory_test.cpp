#include "sigmad/data/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sigmad/data/trajectory_metrics.h"
#include "sigmad/error.h"

namespace sigmad {
namespace {

const DiagonalNoise kNoise;

TEST(Trajectory, StepsHoldTheirFactorsInArrivalOrder) {
  Trajectory t;
  const Factor g0 = Factor::Gps(0, SE2(1, 0, 0), kNoise);
  t.AddStep(std::vector<Factor>{g0});
  const std::vector<Factor> step1 = {Factor::Odom(0, 1, SE2(1, 0, 0), kNoise),
                                     Factor::Gps(1, SE2(2, 0, 0), kNoise)};
  t.AddStep(step1);
  t.AddStep({});  // a step with nothing new but its pose
  EXPECT_EQ(t.num_steps(), 3u);
  EXPECT_EQ(t.num_factors(), 3u);
  EXPECT_EQ(t.StepFactors(0).size(), 1u);
  EXPECT_EQ(t.StepFactors(1).size(), 2u);
  EXPECT_EQ(t.StepFactors(1)[0].type, FactorType::kOdom);
  EXPECT_TRUE(t.StepFactors(2).empty());
}

TEST(Trajectory, RejectsAFactorFromAnotherStep) {
  Trajectory t;
  const std::vector<Factor> wrong = {Factor::Gps(1, SE2(), kNoise)};
  EXPECT_THROW(t.AddStep(wrong), InvalidArgumentError);
  EXPECT_EQ(t.num_steps(), 0u);
}

TEST(Trajectory, AbsoluteGuessUsesGpsThenChainsOdometry) {
  Trajectory t;
  t.AddStep(std::vector<Factor>{Factor::Gps(0, SE2(5, 5, 0.5), kNoise)});
  t.AddStep(std::vector<Factor>{Factor::Odom(0, 1, SE2(1, 0, 0.1), kNoise)});
  t.AddStep(std::vector<Factor>{
      Factor::Odom(1, 2, SE2(1, 0, 0), kNoise),
      Factor::GpsXy(2, Vector2(9, 9), DiagonalNoise(Eigen::Vector2d(1, 1)))});
  const Values guess = t.AbsoluteGuess();
  EXPECT_NEAR(guess.At(0).x(), 5.0, 1e-15);
  const SE2 chained = SE2(5, 5, 0.5) * SE2(1, 0, 0.1);
  EXPECT_NEAR(guess.At(1).x(), chained.x(), 1e-14);
  EXPECT_NEAR(guess.At(1).theta(), chained.theta(), 1e-14);
  EXPECT_NEAR(guess.At(2).x(), 9.0, 1e-15);
  EXPECT_NEAR(guess.At(2).theta(), chained.theta(), 1e-14);
}

TEST(TrajectoryMetrics, RmseDefinitions) {
  const std::vector<SE2> gt = {SE2(0, 0, 0), SE2(1, 0, 3.1)};
  const std::vector<SE2> est = {SE2(3, 4, 0.1), SE2(1, 0, -3.1)};
  const TrajectoryErrors e = CompareTrajectories(est, gt);
  EXPECT_NEAR(e.rmse_t, std::sqrt(25.0 / 2), 1e-12);
  EXPECT_NEAR(e.rmse_t_axis, e.rmse_t / std::sqrt(2.0), 1e-12);
  // The heading error across ±π wraps: 2π − 6.2.
  const double wrapped = 2 * std::numbers::pi - 6.2;
  EXPECT_NEAR(e.rmse_r, std::sqrt((0.01 + wrapped * wrapped) / 2), 1e-12);
  EXPECT_THROW(CompareTrajectories(est, std::vector<SE2>{SE2()}),
               InvalidArgumentError);
}

TEST(TrajectoryMetrics, MeanOverTrajectories) {
  TrajectoryErrorsMean mean;
  mean.Add({1.0, 0.5, 0.1});
  mean.Add({3.0, 1.5, 0.3});
  EXPECT_EQ(mean.count(), 2);
  EXPECT_NEAR(mean.Mean().rmse_t, 2.0, 1e-15);
  EXPECT_NEAR(mean.Mean().rmse_r, 0.2, 1e-15);
}

}  // namespace
}  // namespace sigmad
