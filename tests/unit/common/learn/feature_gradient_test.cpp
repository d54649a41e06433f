// Gradients for feature models (DESIGN.md §4a): the ift gradient of every
// kind of feature weight — on a sigma, a bias, a scale, through a built-in
// feature, a one-hot and a carried one — against fd-central (numeric
// differences of the loss through the replayed smoother) at a converged
// smoother, and forward differences against both.
#include <gtest/gtest.h>

#include <cmath>

#include "../testing/converged_gradient.h"
#include "../testing/exact_smoother.h"
#include "sigmad/data/random.h"
#include "sigmad/learn/gradient.h"

namespace sigmad {
namespace {

const std::array<Vector2, 2> kBeacons = {Vector2(-4, 9), Vector2(12, -3)};

// Odometry with step lengths 0.3-1.1 m whose σ grows with distance and
// turn, a position fix on every third pose carrying its "hdop" (σ grows
// with it), ranges whose noise grows with range and whose bias depends on
// the beacon, and a prior on pose 0.
Trajectory HeteroscedasticRun(std::uint64_t seed, int n) {
  Rng rng(seed);
  Trajectory t;
  t.name = "hetero-" + std::to_string(seed);
  const DiagonalNoise unit3 = DiagonalNoise::Isotropic(3, 1.0);
  const DiagonalNoise unit2 = DiagonalNoise::Isotropic(2, 1.0);
  const DiagonalNoise unit1 = DiagonalNoise::Isotropic(1, 1.0);
  SE2 x(0, 0, 0.2);
  t.ground_truth.push_back(x);
  t.AddStep(std::vector<Factor>{
      Factor::Prior(0, x, DiagonalNoise::Isotropic(3, 0.01))});
  for (int k = 1; k < n; ++k) {
    const double length = 0.3 + 0.8 * rng.Uniform();
    const SE2 motion(length, 0.0, 0.2 * std::sin(0.2 * k + seed));
    x = x * motion;
    t.ground_truth.push_back(x);
    const double grow = std::exp(0.8 * length + 2.0 * std::abs(motion.theta()));
    const SE2 measured(
        motion.translation() +
            grow * Vector2(0.03 * rng.Normal(), 0.02 * rng.Normal()),
        SO2(motion.theta() + grow * 0.01 * rng.Normal()));
    std::vector<Factor> step = {Factor::Odom(k - 1, k, measured, unit3)};
    if (k % 3 == 0) {
      const double hdop = 0.5 + 2.0 * rng.Uniform();
      const double s = 0.3 * std::exp(0.6 * hdop);
      Factor fix = Factor::GpsXy(
          k, x.translation() + s * Vector2(rng.Normal(), rng.Normal()), unit2);
      fix.features.Set("hdop", hdop);
      step.push_back(fix);
    }
    for (int b = 0; b < 2; ++b) {
      const double r = (x.translation() - kBeacons[b]).norm();
      step.push_back(Factor::Range(
          k, b, kBeacons[b],
          r + (b == 1 ? 0.5 : 0.2) + 0.1 * std::exp(0.05 * r) * rng.Normal(),
          unit1));
    }
    t.AddStep(step);
  }
  return t;
}

// A model near, not at, the generating one, with a term on every learned
// weight so that no chain is zero.
ObservationModel StartModel() {
  ObservationModel m;
  m.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d(0.04, 0.03, 0.012)));
  m.SetScale(FactorType::kOdom, 1.0);
  m.Set(FactorType::kGpsXy, DiagonalNoise(Eigen::Vector2d(0.4, 0.35)));
  m.Set(FactorType::kRange, DiagonalNoise::Isotropic(1, 0.12));
  m.SetBias(FactorType::kRange, 0.25);
  const auto set = [&](FactorType type, Quantity q, int d, const char* f,
                       double w) {
    m.SetFeatureWeight(type, q, d, Feature::Parse(f), w);
  };
  set(FactorType::kOdom, Quantity::kSigma, 0, "dist", 0.5);
  set(FactorType::kOdom, Quantity::kSigma, 2, "turn", 1.5);
  set(FactorType::kOdom, Quantity::kScale, 0, "dist", 0.01);
  set(FactorType::kGpsXy, Quantity::kSigma, 0, "hdop", 0.4);
  set(FactorType::kGpsXy, Quantity::kSigma, 1, "hdop", 0.5);
  set(FactorType::kRange, Quantity::kSigma, 0, "range", 0.03);
  set(FactorType::kRange, Quantity::kBias, 0, "beacon:1", 0.2);
  return m;
}

TEST(FeatureGradient, IftAgreesWithFdCentralForEveryKindOfWeight) {
  const std::vector<Trajectory> runs = {HeteroscedasticRun(1, 50),
                                        HeteroscedasticRun(2, 40)};
  const ObservationModel base = StartModel();
  LearningProblem problem(
      runs,
      ModelParameters({"odom.sigma", "odom.x@dist", "odom.theta@turn",
                       "odom.y@turn", "odom.scale@dist", "gps_xy.sigma",
                       "gps_xy.sigma@hdop", "range.sigma@range", "range.sigma",
                       "range.bias", "range.bias@beacon:1", "range.bias@range"},
                      base));
  ASSERT_EQ(problem.parameters.size(), 16);
  EXPECT_EQ(problem.parameters.Name(3), "odom.x@dist");
  EXPECT_TRUE(problem.parameters.IsWeight(3));
  EXPECT_FALSE(problem.parameters.Positive(3));
  problem.smoother = testing::ExactSmoother();
  const Eigen::VectorXd theta = problem.parameters.ToVector(base);
  const GradientResult central =
      testing::ConvergedGradient(problem, theta, GradientMethod::kFdCentral);
  const GradientResult ift =
      testing::ConvergedGradient(problem, theta, GradientMethod::kIft);
  const GradientResult forward =
      testing::ConvergedGradient(problem, theta, GradientMethod::kFd);
  const double scale = central.gradient.norm();
  ASSERT_GT(scale, 0.0);
  EXPECT_LT((ift.gradient - central.gradient).norm(), 1e-3 * scale)
      << ift.gradient.transpose() << "\n"
      << central.gradient.transpose();
  EXPECT_LT((forward.gradient - central.gradient).norm(), 2e-2 * scale);
  for (int k = 0; k < problem.parameters.size(); ++k) {
    // Each coefficient within 1e-3 relative (measured: ~1e-6).
    EXPECT_NEAR(ift.gradient[k], central.gradient[k],
                1e-3 * std::abs(central.gradient[k]) + 1e-6 * scale)
        << problem.parameters.Name(k);
    // Every weight moves the loss: none of them is a dead entry.
    EXPECT_NE(central.gradient[k], 0.0) << problem.parameters.Name(k);
  }
}

TEST(FeatureGradient, IftJacobianAgreesWithItsAdjoint) {
  const std::vector<Trajectory> runs = {HeteroscedasticRun(3, 40)};
  const ObservationModel base = StartModel();
  LearningProblem problem(
      runs, ModelParameters({"odom.sigma@dist", "gps_xy.x@hdop", "range.bias",
                             "range.bias@beacon:1"},
                            base));
  problem.smoother = testing::ExactSmoother();
  const Eigen::VectorXd theta = problem.parameters.ToVector(base);
  ThreadPool pool(1);
  LearningWorkspace workspace(problem.smoother, pool.workers());
  GradientOptions options;
  options.method = GradientMethod::kIft;
  options.polish_iterations = 15;
  const GradientResult adjoint =
      ComputeGradient(problem, theta, options, pool, workspace);
  options.want_jacobian = true;
  const GradientResult jacobian =
      ComputeGradient(problem, theta, options, pool, workspace);
  EXPECT_LT((adjoint.gradient - jacobian.gradient).norm(),
            1e-9 * adjoint.gradient.norm());
}

}  // namespace
}  // namespace sigmad
