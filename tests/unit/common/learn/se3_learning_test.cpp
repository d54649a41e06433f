// Learning on SE(3) poses (nav3d): the replay, the tracking residual and
// its Jacobian, the closed-form MLE, ift against fd-central on a converged
// smoother, and LEO, through the same code as the 2D runs.
#include <gtest/gtest.h>

#include <cmath>

#include "../testing/converged_gradient.h"
#include "../testing/exact_smoother.h"
#include "sigmad/data/nav3d.h"
#include "sigmad/learn/gradient.h"
#include "sigmad/learn/leo.h"
#include "sigmad/learn/mle.h"
#include "sigmad/learn/tracking_loss.h"
#include "sigmad/solve/trajectory_replay.h"

namespace sigmad {
namespace {

Dataset Nav3d(const std::string& preset, int n, int steps, std::uint64_t seed,
              int gps_every = 5) {
  Nav3dOptions o = Nav3dOptions::Preset(preset);
  o.trajectories = n;
  o.steps = steps;
  o.seed = seed;
  o.gps_every = gps_every;
  return GenerateNav3d(o);
}

TEST(Se3Learning, ReplaySmoothsBetterThanTheFixesAndTheOnlineEstimate) {
  const Dataset d = Nav3d("d1", 1, 150, 2);
  const Trajectory& t = d.trajectories[0];
  Isam2 smoother;
  ReplayResult replay;
  ReplayTrajectory(t, &d.generating_model, &smoother, &replay);
  ASSERT_EQ(replay.smoothed3.size(), t.num_steps());
  ASSERT_EQ(replay.online3.size(), t.num_steps());
  EXPECT_TRUE(replay.smoothed.empty());
  const TrajectoryErrors smoothed =
      CompareTrajectories(replay.smoothed3, t.ground_truth3);
  const TrajectoryErrors online =
      CompareTrajectories(replay.online3, t.ground_truth3);
  // A fix alone is off by ‖σ_gps,t‖ ≈ 2.1 m.
  EXPECT_LT(smoothed.rmse_t, 1.0);
  EXPECT_LT(smoothed.rmse_t, online.rmse_t);
  EXPECT_LT(smoothed.rmse_r, 0.1);
}

// ∂r/∂x̂ of the SE(3) tracking residual against central differences of a
// right perturbation, with and without the heading.
TEST(Se3Learning, TrackingResidualJacobianMatchesCentralDifferences) {
  const SE3 truth(Vector3(1, 2, 3), SO3::FromRollPitchYaw(0.2, -0.1, 2.0));
  Vector6 offset;
  offset << 0.3, -0.2, 0.5, 0.1, -0.3, 0.2;
  const SE3 estimate = truth.Retract(offset);
  for (bool heading : {true, false}) {
    Matrix6 J;
    PoseTrackingResidual(estimate, truth, heading, &J);
    Matrix6 numeric;
    const double h = 1e-6;
    for (int c = 0; c < 6; ++c) {
      Vector6 d = Vector6::Zero();
      d[c] = h;
      numeric.col(c) =
          (PoseTrackingResidual(estimate.Retract(d), truth, heading) -
           PoseTrackingResidual(estimate.Retract(-d), truth, heading)) /
          (2 * h);
    }
    EXPECT_LT((J - numeric).norm(), 1e-7) << heading;
  }
  EXPECT_LT((PoseTrackingResidual(estimate, truth, true) - offset).norm(),
            1e-12);
}

TEST(Se3Learning, MleFindsTheGeneratingSigmas) {
  const Dataset d = Nav3d("d1", 10, 200, 6);
  const ModelParameters parameters({"odom3.sigma", "gps3.sigma"},
                                   d.generating_model);
  const Eigen::VectorXd mle =
      parameters.ToVector(MaximumLikelihoodModel(d.trajectories, parameters));
  const Eigen::VectorXd truth = parameters.ToVector(d.generating_model);
  ASSERT_EQ(mle.size(), 12);
  for (int k = 0; k < 12; ++k) {
    // 1990 odometry and 400 gps residuals per component.
    EXPECT_NEAR(mle[k] / truth[k], 1.0, 0.12) << parameters.Name(k);
  }
}

TEST(Se3Learning, IftAgreesWithFdCentralOnSe3Poses) {
  const Dataset d = Nav3d("d1", 2, 30, 9, 3);
  ObservationModel base = d.generating_model;
  base.SetScale(FactorType::kOdom3, 1.02);
  for (RobustKind kernel : {RobustKind::kNone, RobustKind::kCauchy}) {
    SCOPED_TRACE(RobustKindName(kernel));
    ObservationModel m = base;
    if (kernel != RobustKind::kNone) {
      m.SetRobust(FactorType::kGps3, RobustKernel::Make(kernel, 1.5));
    }
    LearningProblem problem(
        d.trajectories,
        ModelParameters({"odom3.sigma", "gps3.sigma", "odom3.scale"}, m));
    problem.smoother = testing::ExactSmoother();
    const Eigen::VectorXd central = testing::ExpectIftMatchesFdCentral(
        problem, problem.parameters.ToVector(m));
    for (int k = 0; k < problem.parameters.size(); ++k) {
      EXPECT_NE(central[k], 0.0) << problem.parameters.Name(k);
    }
  }
}

TEST(Se3Learning, FdDescendsTowardTheGeneratingSigmas) {
  const Dataset d = Nav3d("d1", 3, 60, 12);
  const ModelParameters parameters({"odom3.sigma", "gps3.sigma"},
                                   d.generating_model);
  LearningProblem problem(d.trajectories, parameters);
  ThreadPool pool(2);
  LearningWorkspace workspace(problem.smoother, pool.workers());
  // Every sigma twice the generating one: the loss falls along −∇L.
  const Eigen::VectorXd theta = 2.0 * parameters.ToVector(d.generating_model);
  GradientOptions options;
  options.method = GradientMethod::kFd;
  const GradientResult g =
      ComputeGradient(problem, theta, options, pool, workspace);
  ASSERT_TRUE(g.gradient.allFinite());
  const Eigen::VectorXd step =
      theta -
      0.05 * theta.cwiseProduct(theta).cwiseProduct(g.gradient.normalized());
  const double before = EvaluateLoss(problem, theta, pool, workspace).loss;
  const double after = EvaluateLoss(problem, step, pool, workspace).loss;
  EXPECT_LT(after, before);
}

TEST(Se3Learning, LeoRunsOnSe3Poses) {
  const Dataset d = Nav3d("d1", 1, 40, 4);
  LearningProblem problem(
      d.trajectories,
      ModelParameters({"odom3.sigma", "gps3.sigma"}, d.generating_model));
  ThreadPool pool(1);
  LearningWorkspace workspace(problem.smoother, pool.workers());
  const Eigen::VectorXd sigma = problem.parameters.ToVector(d.generating_model);
  const LeoGradient g = ComputeLeoGradient(
      problem, sigma.cwiseProduct(sigma).cwiseInverse(), {}, pool, workspace);
  ASSERT_EQ(g.gradient.size(), 12);
  EXPECT_TRUE(g.gradient.allFinite());
  EXPECT_TRUE(std::isfinite(g.loss));
  EXPECT_LT(g.smoothed.rmse_t, 1.5);
}

}  // namespace
}  // namespace sigmad
