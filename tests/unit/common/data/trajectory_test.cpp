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

SE3 Pose3(double x, double y, double z, double yaw) {
  return SE3(Vector3(x, y, z), SO3::FromRollPitchYaw(0.1, -0.2, yaw));
}

const DiagonalNoise kNoise6(Eigen::VectorXd::Ones(6));

TEST(Trajectory, AnSe3RunTakesFactorsOnSe3PosesOnly) {
  Trajectory t;
  t.pose_kind = VariableKind::kPose3;
  t.AddStep(std::vector<Factor>{Factor::Gps3(0, Pose3(1, 2, 3, 0), kNoise6)});
  EXPECT_THROW(
      t.AddStep(std::vector<Factor>{Factor::Odom(0, 1, SE2(1, 0, 0), kNoise)}),
      InvalidArgumentError);
  EXPECT_EQ(t.num_steps(), 1u);
  EXPECT_FALSE(t.has_ground_truth());
  t.ground_truth3 = {Pose3(1, 2, 3, 0)};
  EXPECT_TRUE(t.has_ground_truth());
  // And an SE(2) run refuses them.
  Trajectory planar;
  EXPECT_THROW(planar.AddStep(std::vector<Factor>{
                   Factor::Gps3(0, Pose3(1, 2, 3, 0), kNoise6)}),
               InvalidArgumentError);
}

TEST(Trajectory, AbsoluteGuessOfAnSe3RunChainsOdometryBetweenFixes) {
  Trajectory t;
  t.pose_kind = VariableKind::kPose3;
  const SE3 start = Pose3(5, 5, 10, 0.5);
  const SE3 step = Pose3(1, 0, 0.2, 0.1);
  t.AddStep(std::vector<Factor>{Factor::Gps3(0, start, kNoise6)});
  t.AddStep(std::vector<Factor>{Factor::Odom3(0, 1, step, kNoise6)});
  t.AddStep(std::vector<Factor>{
      Factor::Odom3(1, 2, step, kNoise6),
      Factor::GpsXyz(2, Vector3(9, 9, 9),
                     DiagonalNoise(Eigen::Vector3d(1, 1, 1)))});
  const Values guess = t.AbsoluteGuess();
  ASSERT_EQ(guess.size(), 3u);
  EXPECT_EQ(guess.kind(0), VariableKind::kPose3);
  EXPECT_LT((guess.pose3_at_slot(0).Vector() - start.Vector()).norm(), 1e-15);
  const SE3 chained = start * step;
  EXPECT_LT((guess.pose3_at_slot(1).Vector() - chained.Vector()).norm(), 1e-14);
  // The position fix with the chained rotation.
  const SE3& third = guess.pose3_at_slot(2);
  EXPECT_LT((third.translation() - Vector3(9, 9, 9)).norm(), 1e-15);
  EXPECT_LT(
      (third.rotation().Matrix() - (chained * step).rotation().Matrix()).norm(),
      1e-14);
  t.ground_truth3 = {start, chained, third};
  EXPECT_EQ(t.GroundTruthValues().kind(2), VariableKind::kPose3);
}

TEST(TrajectoryMetrics, Se3RmseDefinitions) {
  const std::vector<SE3> truth = {Pose3(0, 0, 0, 0), Pose3(1, 0, 0, 0)};
  // Off by (0, 0, 2) and by a 0.3 rad turn about some axis.
  std::vector<SE3> estimate = truth;
  estimate[0] = SE3(Vector3(0, 0, 2), truth[0].rotation());
  estimate[1] = SE3(truth[1].translation(),
                    truth[1].rotation() *
                        SO3::Exp(Vector3(0.3, 0.0, 0.4).normalized() * 0.3));
  const TrajectoryErrors e = CompareTrajectories(estimate, truth);
  EXPECT_NEAR(e.rmse_t, std::sqrt(4.0 / 2.0), 1e-14);
  EXPECT_NEAR(e.rmse_t_axis, std::sqrt(4.0 / 6.0), 1e-14);
  EXPECT_NEAR(e.rmse_r, std::sqrt(0.09 / 2.0), 1e-12);
  EXPECT_THROW(CompareTrajectories(std::span<const SE3>(estimate).first(1),
                                   std::span<const SE3>(truth)),
               InvalidArgumentError);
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
