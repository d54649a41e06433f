// Gradients and closed forms for every kind of θ entry (DESIGN.md §4a): a
// range-only robot whose model has an odometry scale, a range bias and a
// robust kernel on the ranges; ift against fd-central at a converged
// smoother, with a ground truth that has a heading and one that has not.
#include <gtest/gtest.h>

#include <cmath>

#include "../testing/converged_gradient.h"
#include "../testing/exact_smoother.h"
#include "sigmad/data/random.h"
#include "sigmad/error.h"
#include "sigmad/learn/gradient.h"
#include "sigmad/learn/mle.h"

namespace sigmad {
namespace {

constexpr double kTrueScale = 1.03;  // odometry reads 3 % short
constexpr double kTrueBias = 0.8;    // ranges read 0.8 m long
const std::array<Vector2, 3> kBeacons = {Vector2(-5, 10), Vector2(15, -2),
                                         Vector2(6, 20)};

// Odometry (0.05, 0.02, 0.03) read short by kTrueScale, ranges σ 0.3 read
// long by kTrueBias with every 13th an outlier (+4 m), a prior on pose 0.
Trajectory RangeRun(std::uint64_t seed, int n, bool heading) {
  Rng rng(seed);
  Trajectory t;
  t.name = "range-" + std::to_string(seed);
  t.ground_truth_heading = heading;
  const DiagonalNoise unit3 = DiagonalNoise::Isotropic(3, 1.0);
  const DiagonalNoise unit1 = DiagonalNoise::Isotropic(1, 1.0);
  SE2 x(0, 0, 0.3);
  t.ground_truth.push_back(x);
  const Factor prior = Factor::Prior(0, x, DiagonalNoise::Isotropic(3, 0.01));
  t.AddStep(std::span<const Factor>(&prior, 1));
  for (int k = 1; k < n; ++k) {
    const SE2 motion(0.5, 0.0, 0.12 * std::sin(0.15 * k + seed));
    x = x * motion;
    t.ground_truth.push_back(x);
    const SE2 measured(motion.translation() / kTrueScale +
                           Vector2(0.05 * rng.Normal(), 0.02 * rng.Normal()),
                       SO2(motion.theta() + 0.03 * rng.Normal()));
    std::vector<Factor> step = {Factor::Odom(k - 1, k, measured, unit3)};
    // A compass on every fifth pose, reading 0.05 rad high.
    if (k % 5 == 0) {
      step.push_back(
          Factor::Heading(k, x.theta() + 0.05 + 0.02 * rng.Normal(), unit1));
    }
    for (int b = 0; b < 3; ++b) {
      const double outlier = (k * 3 + b) % 13 == 0 ? 4.0 : 0.0;
      step.push_back(Factor::Range(k, b, kBeacons[b],
                                   (x.translation() - kBeacons[b]).norm() +
                                       kTrueBias + outlier + 0.3 * rng.Normal(),
                                   unit1));
    }
    t.AddStep(step);
  }
  return t;
}

ObservationModel Model(RobustKind kernel) {
  ObservationModel m;
  m.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d(0.06, 0.03, 0.02)));
  m.SetScale(FactorType::kOdom, 1.01);
  m.Set(FactorType::kRange, DiagonalNoise::Isotropic(1, 0.4));
  m.SetBias(FactorType::kRange, 0.5);
  m.Set(FactorType::kHeading, DiagonalNoise::Isotropic(1, 0.03));
  m.SetBias(FactorType::kHeading, -0.02);
  if (kernel != RobustKind::kNone) {
    m.SetRobust(FactorType::kRange, RobustKernel::Make(kernel, 2.5));
  }
  return m;
}

TEST(ModelGradient, IftAgreesWithFdCentralForEveryKindOfEntry) {
  for (bool heading : {true, false}) {
    for (RobustKind kernel :
         {RobustKind::kNone, RobustKind::kHuber, RobustKind::kCauchy}) {
      SCOPED_TRACE(std::string(RobustKindName(kernel)) +
                   (heading ? "" : ", x, y only"));
      const std::vector<Trajectory> runs = {RangeRun(1, 60, heading),
                                            RangeRun(2, 50, heading)};
      const ObservationModel base = Model(kernel);
      std::vector<std::string> learn = {"odom.sigma",    "odom.scale",
                                        "range.sigma",   "range.bias",
                                        "heading.sigma", "heading.bias"};
      if (kernel != RobustKind::kNone) learn.push_back("range.robust");
      LearningProblem problem(runs, ModelParameters(learn, base));
      problem.smoother = testing::ExactSmoother();
      testing::ExpectIftMatchesFdCentral(problem,
                                         problem.parameters.ToVector(base));
    }
  }
}

TEST(ModelGradient, ClosedFormFindsTheBiasAndTheScale) {
  std::vector<Trajectory> runs;
  for (std::uint64_t s = 1; s <= 6; ++s) runs.push_back(RangeRun(s, 150, true));
  const ModelParameters parameters(
      {"odom.sigma", "odom.scale", "range.sigma", "range.bias", "heading.bias"},
      Model(RobustKind::kNone));
  const ObservationModel mle = MaximumLikelihoodModel(runs, parameters);
  // The compass reads 0.05 rad high: β = 0.05 makes e = φ + β − z vanish.
  EXPECT_NEAR(*mle.Bias(FactorType::kHeading), 0.05, 0.01);
  // Least squares of Δ on the measured z, which carries noise of its own
  // (σ 0.05 m, 0.02 m on 0.485 m steps), is attenuated by
  // |z|² / (|z|² + σx² + σy²): errors in variables.
  const double m2 = std::pow(0.5 / kTrueScale, 2);
  EXPECT_NEAR(*mle.Scale(FactorType::kOdom),
              kTrueScale * m2 / (m2 + 0.05 * 0.05 + 0.02 * 0.02), 0.006);
  // The outliers (+4 m on 1 in 13) pull the mean: 0.8 + 4/13.
  EXPECT_NEAR(*mle.Bias(FactorType::kRange), kTrueBias + 4.0 / 13.0, 0.05);
  EXPECT_NEAR(mle.Get(FactorType::kOdom).sigmas()[2], 0.03, 0.004);
}

TEST(ModelParameters, NamesKindsAndRoundTrips) {
  const ObservationModel base = Model(RobustKind::kHuber);
  const ModelParameters p(
      {"odom.x", "odom.scale", "range.sigma", "range.bias", "range.huber"},
      base);
  ASSERT_EQ(p.size(), 5);
  EXPECT_EQ(p.Name(0), "odom.x");
  EXPECT_EQ(p.Name(1), "odom.scale");
  EXPECT_EQ(p.Name(2), "range.sigma");
  EXPECT_EQ(p.Name(3), "range.bias");
  EXPECT_EQ(p.Name(4), "range.huber");
  EXPECT_FALSE(p.Positive(3));
  EXPECT_TRUE(p.Positive(4));
  EXPECT_FALSE(p.Contains(FactorType::kOdom)) << "only odom.x";
  EXPECT_TRUE(p.Contains(FactorType::kRange));
  // θ ↔ model is exact, and what θ does not name comes from the base.
  Eigen::VectorXd theta = p.ToVector(base);
  theta << 0.2, 0.97, 1.1, -0.3, 3.0;
  const ObservationModel m = p.ToModel(theta);
  EXPECT_EQ(m.Get(FactorType::kOdom).sigmas().head<3>(),
            Eigen::Vector3d(0.2, 0.03, 0.02));
  EXPECT_EQ(*m.Bias(FactorType::kRange), -0.3);
  EXPECT_EQ(m.Robust(FactorType::kRange).c, 3.0);
  EXPECT_EQ(m.Robust(FactorType::kRange).kind, RobustKind::kHuber);
  EXPECT_EQ(p.ToVector(m), theta);
  // A bias steps by at least the relative step near 0.
  EXPECT_EQ(p.Step(3, 0.0, 1e-4), 1e-4);
  EXPECT_EQ(p.Step(0, 0.2, 1e-4), 0.2 * 1e-4);
  // Bad entries are named.
  EXPECT_THROW(p.ToModel(Eigen::VectorXd::Constant(5, -1.0)),
               InvalidArgumentError);
  EXPECT_THROW(ModelParameters({"odom.bias"}, base), InvalidArgumentError);
  EXPECT_THROW(ModelParameters({"range.scale"}, base), InvalidArgumentError);
  EXPECT_THROW(ModelParameters({"range.tukey"}, base), InvalidArgumentError);
  EXPECT_THROW(ModelParameters({"odom.robust"}, base), InvalidArgumentError);
  EXPECT_THROW(ModelParameters({"gps.sigma"}, base), InvalidArgumentError);
  EXPECT_THROW(ModelParameters({"range.bias", "range.bias"}, base),
               InvalidArgumentError);
  EXPECT_THROW(ModelParameters({"lidar.sigma"}, base), InvalidArgumentError);
  // The default over a model with a bias and a scale learns them too.
  const std::vector<Trajectory> runs = {RangeRun(1, 10, true)};
  const ModelParameters d = ModelParameters::ForTrajectories(runs, base);
  // odom σ, range σ, heading σ, odom scale, range and heading bias.
  EXPECT_EQ(d.size(), 3 + 1 + 1 + 1 + 1 + 1);
}

}  // namespace
}  // namespace sigmad
