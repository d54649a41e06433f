// Learning bearing_range to surveyed landmarks (DESIGN.md §4a): its sigmas,
// both bias components (bearing and range offsets) and feature weights on
// them (a range-dependent range sigma, a per-robot bearing offset through
// robot:N), and reproduce --mrclam's whole feature model: ift against
// fd-central at a converged smoother, and the
// maximum-likelihood fit recovering a known generating model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "../testing/beacon_run.h"
#include "../testing/converged_gradient.h"
#include "../testing/exact_smoother.h"
#include "sigmad/error.h"
#include "sigmad/learn/gradient.h"
#include "sigmad/learn/mle.h"

namespace sigmad {
namespace {

using testing::BeaconRun;
using testing::BeaconRunModel;

// The generating model of the feature tests: σ_r = 0.05 · exp(0.1 · r),
// robot 1's bearing reading 0.04 rad more than robot 0's.
BeaconRunModel FeatureTruth() {
  BeaconRunModel m;
  m.range_sigma = 0.05;
  m.range_sigma_per_m = 0.1;
  m.robot1_bearing_bias = 0.04;
  return m;
}

// ift against fd-central on `learn` over `base`, every entry's gradient
// nonzero (each one moves the loss).
void ExpectIftMatchesFdCentral(const std::vector<Trajectory>& runs,
                               const std::vector<std::string>& learn,
                               const ObservationModel& base) {
  LearningProblem problem(runs, ModelParameters(learn, base));
  problem.smoother = testing::ExactSmoother();
  const Eigen::VectorXd central = testing::ExpectIftMatchesFdCentral(
      problem, problem.parameters.ToVector(base));
  for (int k = 0; k < problem.parameters.size(); ++k) {
    EXPECT_NE(central[k], 0.0) << problem.parameters.Name(k);
  }
}

TEST(BeaconGradient, IftAgreesWithFdCentralOnSigmasAndBothBiases) {
  const std::vector<Trajectory> runs = {BeaconRun(1, 50), BeaconRun(2, 40)};
  // Away from the truth, so that every entry has a gradient.
  ObservationModel base;
  base.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d(0.08, 0.02, 0.03)));
  base.Set(FactorType::kBearingRange,
           DiagonalNoise(Eigen::Vector2d(0.05, 0.2)));
  base.SetBias(FactorType::kBearingRange, -0.01, 0);
  base.SetBias(FactorType::kBearingRange, 0.1, 1);
  for (RobustKind kernel : {RobustKind::kNone, RobustKind::kHuber}) {
    SCOPED_TRACE(RobustKindName(kernel));
    ObservationModel m = base;
    if (kernel != RobustKind::kNone) {
      m.SetRobust(FactorType::kBearingRange, RobustKernel::Make(kernel, 1.5));
    }
    ExpectIftMatchesFdCentral(
        runs, {"odom.sigma", "bearing_range.sigma", "bearing_range.bias"}, m);
  }
}

TEST(BeaconGradient, IftAgreesWithFdCentralOnFeatureWeights) {
  const BeaconRunModel truth = FeatureTruth();
  const std::vector<Trajectory> runs = {BeaconRun(5, 40, truth, 0),
                                        BeaconRun(6, 40, truth, 1)};
  ObservationModel base;
  base.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d(0.08, 0.02, 0.03)));
  base.Set(FactorType::kBearingRange,
           DiagonalNoise(Eigen::Vector2d(0.05, 0.2)));
  base.SetBias(FactorType::kBearingRange, 0.0, 0);
  base.SetFeatureWeight(FactorType::kBearingRange, Quantity::kSigma, 1,
                        Feature::Parse("range"), 0.02);
  base.SetFeatureWeight(FactorType::kBearingRange, Quantity::kBias, 0,
                        Feature::Parse("robot:1"), 0.01);
  ExpectIftMatchesFdCentral(
      runs,
      {"bearing_range.sigma", "bearing_range.range@range",
       "bearing_range.bias_bearing", "bearing_range.bias_bearing@robot:1",
       "bearing_range.bias_range"},
      base);
}

// The feature model `sigmactl reproduce --mrclam` learns, every entry at
// once: odometry σ per second (the held term 0.5 · log_dt) and of the
// carried speed v, a range-dependent range sigma, both biases with
// per-robot bearing offsets (robot:2, robot:3 against robot 1), and the
// threshold of a Cauchy kernel on the readings.
TEST(BeaconGradient, IftAgreesWithFdCentralOnTheMrclamFeatureModel) {
  BeaconRunModel truth = FeatureTruth();
  std::vector<Trajectory> runs;
  for (int robot = 1; robot <= 3; ++robot) {
    Trajectory t = BeaconRun(10 + robot, 30, truth, robot);
    Trajectory carried;
    carried.name = t.name;
    carried.ground_truth = t.ground_truth;
    for (std::size_t k = 0; k < t.num_steps(); ++k) {
      std::vector<Factor> step;
      for (Factor f : t.StepFactors(k)) {
        if (f.type == FactorType::kOdom) {
          f.features.Set("dt", 0.5);
          f.features.Set("v",
                         0.4 + 0.3 * std::sin(0.7 * static_cast<double>(k)));
        }
        f.features.Set("robot", robot);
        step.push_back(f);
      }
      carried.AddStep(step);
    }
    runs.push_back(std::move(carried));
  }
  ObservationModel base;
  base.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d(0.1, 0.04, 0.03)));
  for (int d = 0; d < 3; ++d) {
    base.SetFeatureWeight(FactorType::kOdom, Quantity::kSigma, d,
                          Feature::Parse("log_dt"), 0.5);
    base.SetFeatureWeight(FactorType::kOdom, Quantity::kSigma, d,
                          Feature::Parse("v"), 0.2);
  }
  base.Set(FactorType::kBearingRange,
           DiagonalNoise(Eigen::Vector2d(0.05, 0.2)));
  base.SetBias(FactorType::kBearingRange, 0.01, 0);
  base.SetBias(FactorType::kBearingRange, -0.02, 1);
  base.SetFeatureWeight(FactorType::kBearingRange, Quantity::kSigma, 1,
                        Feature::Parse("range"), 0.02);
  base.SetFeatureWeight(FactorType::kBearingRange, Quantity::kBias, 0,
                        Feature::Parse("robot:2"), 0.01);
  base.SetFeatureWeight(FactorType::kBearingRange, Quantity::kBias, 0,
                        Feature::Parse("robot:3"), -0.01);
  base.SetRobust(FactorType::kBearingRange,
                 RobustKernel::Make(RobustKind::kCauchy, 2.0));
  ExpectIftMatchesFdCentral(
      runs,
      {"odom.sigma", "odom.sigma@v", "bearing_range.sigma",
       "bearing_range.range@range", "bearing_range.bias",
       "bearing_range.bias_bearing@robot:2",
       "bearing_range.bias_bearing@robot:3", "bearing_range.robust"},
      base);
}

TEST(BeaconMle, RecoversTheSigmasAndBothBiases) {
  const BeaconRunModel truth;
  std::vector<Trajectory> runs;
  for (std::uint64_t s = 1; s <= 4; ++s) runs.push_back(BeaconRun(s, 200));
  ObservationModel start;
  start.Set(FactorType::kOdom, DiagonalNoise::Isotropic(3, 1.0));
  start.Set(FactorType::kBearingRange, DiagonalNoise::Isotropic(2, 1.0));
  const ObservationModel mle = MaximumLikelihoodModel(
      runs,
      ModelParameters(
          {"odom.sigma", "bearing_range.sigma", "bearing_range.bias"}, start));
  const Eigen::Vector3d br =
      mle.Get(FactorType::kBearingRange).sigmas().head<3>();
  EXPECT_NEAR(br[0], truth.bearing_sigma, 0.003);
  EXPECT_NEAR(br[1], truth.range_sigma, 0.008);
  EXPECT_NEAR(*mle.Bias(FactorType::kBearingRange, 0), truth.bearing_bias,
              0.003);
  EXPECT_NEAR(*mle.Bias(FactorType::kBearingRange, 1), truth.range_bias, 0.01);
  EXPECT_NEAR(mle.Get(FactorType::kOdom).sigmas()[0], truth.odom_sigmas[0],
              0.006);
}

TEST(BeaconMle, RecoversARangeDependentSigmaAndARobotsOffset) {
  const BeaconRunModel truth = FeatureTruth();
  std::vector<Trajectory> runs;
  for (std::uint64_t s = 1; s <= 6; ++s) {
    runs.push_back(BeaconRun(s, 200, truth, static_cast<int>(s % 2)));
  }
  ObservationModel start;
  start.Set(FactorType::kOdom, DiagonalNoise::Isotropic(3, 1.0));
  start.Set(FactorType::kBearingRange, DiagonalNoise::Isotropic(2, 1.0));
  const ObservationModel mle = MaximumLikelihoodModel(
      runs, ModelParameters(
                {"bearing_range.sigma", "bearing_range.range@range",
                 "bearing_range.bias", "bearing_range.bias_bearing@robot:1"},
                start));
  const Feature range = Feature::Parse("range");
  const Feature robot1 = Feature::Parse("robot:1");
  EXPECT_NEAR(mle.Get(FactorType::kBearingRange).sigmas()[1], truth.range_sigma,
              0.01);
  EXPECT_NEAR(mle.FeatureWeightOf(FactorType::kBearingRange, Quantity::kSigma,
                                  1, range),
              truth.range_sigma_per_m, 0.02);
  EXPECT_NEAR(*mle.Bias(FactorType::kBearingRange, 0), truth.bearing_bias,
              0.003);
  EXPECT_NEAR(mle.FeatureWeightOf(FactorType::kBearingRange, Quantity::kBias, 0,
                                  robot1),
              truth.robot1_bearing_bias, 0.004);
  EXPECT_NEAR(*mle.Bias(FactorType::kBearingRange, 1), truth.range_bias, 0.01);
}

TEST(BeaconParameters, NamesEachBiasComponentAndRoundTrips) {
  ObservationModel base;
  base.Set(FactorType::kBearingRange, DiagonalNoise(Eigen::Vector2d(0.1, 1)));
  const ModelParameters p({"bearing_range.sigma", "bearing_range.bias",
                           "bearing_range.bias_range@range"},
                          base);
  ASSERT_EQ(p.size(), 5);
  EXPECT_EQ(p.Name(0), "bearing_range.bearing");
  EXPECT_EQ(p.Name(1), "bearing_range.range");
  EXPECT_EQ(p.Name(2), "bearing_range.bias_bearing");
  EXPECT_EQ(p.Name(3), "bearing_range.bias_range");
  EXPECT_EQ(p.Name(4), "bearing_range.bias_range@range");
  EXPECT_FALSE(p.Positive(2));
  EXPECT_FALSE(p.Positive(3));
  Eigen::VectorXd theta(5);
  theta << 0.02, 0.3, 0.01, -0.2, 0.005;
  const ObservationModel m = p.ToModel(theta);
  EXPECT_EQ(*m.Bias(FactorType::kBearingRange, 0), 0.01);
  EXPECT_EQ(*m.Bias(FactorType::kBearingRange, 1), -0.2);
  EXPECT_EQ(p.ToVector(m), theta);
  // One component by name; the names read back.
  const ModelParameters one({"bearing_range.bias_bearing"}, base);
  ASSERT_EQ(one.size(), 1);
  EXPECT_EQ(one.ComponentOf(0), 0);
  for (int k = 0; k < p.size(); ++k) {
    EXPECT_EQ(ModelParameters({p.Name(k)}, base).Name(0), p.Name(k));
  }
  EXPECT_THROW(ModelParameters({"range.bias_range"}, base),
               InvalidArgumentError);
  // The default θ of data whose model declares the biases has both.
  ObservationModel declared = base;
  declared.SetBias(FactorType::kBearingRange, 0.0, 0);
  const std::vector<Trajectory> runs = {BeaconRun(1, 5)};
  const ModelParameters all = ModelParameters::ForTrajectories(runs, declared);
  std::vector<std::string> names;
  for (int k = 0; k < all.size(); ++k) names.push_back(all.Name(k));
  EXPECT_NE(std::find(names.begin(), names.end(), "bearing_range.bias_range"),
            names.end());
}

}  // namespace
}  // namespace sigmad
