#include "sigmad/learn/gradient.h"

#include <gtest/gtest.h>

#include "../testing/exact_smoother.h"
#include "sigmad/data/nav2d.h"
#include "sigmad/error.h"

namespace sigmad {
namespace {

Dataset Train(const char* preset, int n, int steps, std::uint64_t seed) {
  Nav2dOptions o = Nav2dOptions::Preset(preset);
  o.trajectories = n;
  o.steps = steps;
  o.seed = seed;
  return GenerateNav2d(o);
}

Eigen::VectorXd Theta() {
  Eigen::VectorXd theta(6);
  theta << 0.3, 0.2, 0.05, 0.7, 1.5, 0.2;
  return theta;
}

GradientResult Gradient(const LearningProblem& problem, GradientMethod method,
                        int threads, int polish = 0) {
  ThreadPool pool(threads);
  LearningWorkspace workspace(problem.smoother, pool.workers());
  GradientOptions options;
  options.method = method;
  options.polish_iterations = polish;
  return ComputeGradient(problem, Theta(), options, pool, workspace);
}

double RelativeDifference(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).norm() / b.norm();
}

TEST(Gradient, FdAgreesWithACentralDifferenceOfTheLoss) {
  const Dataset d = Train("d1", 2, 40, 3);
  LearningProblem problem(d.trajectories,
                          ModelParameters::ForTrajectories(d.trajectories));
  problem.smoother = testing::ExactSmoother();
  problem.lambda = 0.01;
  const GradientResult fd = Gradient(problem, GradientMethod::kFd, 1, 2);
  // The loss itself, differentiated numerically from outside.
  ThreadPool pool(1);
  LearningWorkspace workspace(problem.smoother, 1);
  Eigen::VectorXd numeric(6);
  for (int k = 0; k < 6; ++k) {
    const double h = 1e-4 * Theta()[k];
    Eigen::VectorXd plus = Theta(), minus = Theta();
    plus[k] += h;
    minus[k] -= h;
    GradientOptions loss_only;
    loss_only.polish_iterations = 2;
    // Loss at θ ± h through the same polished replays.
    auto loss = [&](const Eigen::VectorXd& theta) {
      return ComputeGradient(problem, theta, loss_only, pool, workspace).loss;
    };
    numeric[k] = (loss(plus) - loss(minus)) / (2 * h);
  }
  EXPECT_LT(RelativeDifference(fd.gradient, numeric), 1e-3)
      << fd.gradient.transpose() << "\n"
      << numeric.transpose();
}

TEST(Gradient, IftAgreesWithCentralDifferencesAtAConvergedSmoother) {
  for (const char* preset : {"d1", "d2"}) {
    const Dataset d = Train(preset, 3, 100, 5);
    LearningProblem problem(d.trajectories,
                            ModelParameters::ForTrajectories(d.trajectories));
    const GradientResult central =
        Gradient(problem, GradientMethod::kFdCentral, 2, 10);
    const GradientResult ift = Gradient(problem, GradientMethod::kIft, 2, 10);
    // 1e-3 relative, as vectors; and each component to 1e-2 of its own.
    EXPECT_LT(RelativeDifference(ift.gradient, central.gradient), 1e-3)
        << preset << "\n"
        << ift.gradient.transpose() << "\n"
        << central.gradient.transpose();
    for (int k = 0; k < 6; ++k) {
      EXPECT_NEAR(ift.gradient[k], central.gradient[k],
                  1e-2 * std::abs(central.gradient[k]))
          << preset << " " << problem.parameters.Name(k);
    }
    EXPECT_DOUBLE_EQ(ift.loss, central.loss);
  }
}

TEST(Gradient, IftJacobianAndAdjointAgree) {
  const Dataset d = Train("d1", 2, 60, 6);
  LearningProblem problem(d.trajectories,
                          ModelParameters::ForTrajectories(d.trajectories));
  ThreadPool pool(1);
  LearningWorkspace workspace(problem.smoother, 1);
  GradientOptions options;
  options.method = GradientMethod::kIft;
  const GradientResult adjoint =
      ComputeGradient(problem, Theta(), options, pool, workspace);
  options.want_jacobian = true;
  const GradientResult forward =
      ComputeGradient(problem, Theta(), options, pool, workspace);
  EXPECT_LT(RelativeDifference(adjoint.gradient, forward.gradient), 1e-9);
  EXPECT_LT(RelativeDifference(forward.jtr, forward.gradient), 1e-12);
  EXPECT_TRUE(forward.jtj.isApprox(forward.jtj.transpose()));
}

TEST(Gradient, ResultsAreBitIdenticalForAnyThreadCount) {
  const Dataset d = Train("d2", 4, 50, 7);
  const LearningProblem problem(
      d.trajectories, ModelParameters::ForTrajectories(d.trajectories));
  for (GradientMethod m : {GradientMethod::kFd, GradientMethod::kIft}) {
    const GradientResult one = Gradient(problem, m, 1);
    const GradientResult two = Gradient(problem, m, 2);
    const GradientResult three = Gradient(problem, m, 3);
    EXPECT_EQ(one.loss, two.loss);
    EXPECT_EQ(one.gradient, two.gradient);
    EXPECT_EQ(one.gradient, three.gradient);
  }
}

TEST(Gradient, IftRefusesTheOnlineLoss) {
  const Dataset d = Train("d1", 1, 10, 1);
  LearningProblem problem(d.trajectories,
                          ModelParameters::ForTrajectories(d.trajectories));
  problem.loss = LossMode::kOnline;
  EXPECT_THROW(Gradient(problem, GradientMethod::kIft, 1),
               InvalidArgumentError);
  EXPECT_NO_THROW(Gradient(problem, GradientMethod::kFd, 1));
}

TEST(Gradient, RegularizationAddsItsGradient) {
  const Dataset d = Train("d1", 1, 30, 2);
  LearningProblem problem(d.trajectories,
                          ModelParameters::ForTrajectories(d.trajectories));
  const GradientResult plain = Gradient(problem, GradientMethod::kIft, 1);
  problem.lambda = 0.5;
  const GradientResult regular = Gradient(problem, GradientMethod::kIft, 1);
  EXPECT_NEAR(regular.loss - plain.loss, 0.5 * Theta().squaredNorm(), 1e-9);
  EXPECT_LT((regular.gradient - plain.gradient - Theta()).norm(), 1e-9);
}

}  // namespace
}  // namespace sigmad
