// The heteroscedastic generator (nav2d preset h1: noise from a known
// feature model, DESIGN.md §4a) and the maximum-likelihood fit of feature
// models against it.
#include <gtest/gtest.h>

#include <cmath>

#include "sigmad/data/nav2d.h"
#include "sigmad/learn/mle.h"

namespace sigmad {
namespace {

Nav2dOptions H1(int trajectories, int steps, std::uint64_t seed) {
  Nav2dOptions o = Nav2dOptions::Preset("h1");
  o.trajectories = trajectories;
  o.steps = steps;
  o.seed = seed;
  return o;
}

const std::vector<std::string> kFeatureLearn = {"odom.sigma", "odom.sigma@dist",
                                                "odom.sigma@turn", "gps.sigma",
                                                "gps.sigma@quality"};

TEST(HeteroscedasticNav2d, FactorsCarryTheGeneratingModelEvaluated) {
  const Dataset data = GenerateNav2d(H1(2, 300, 4));
  const ObservationModel& model = data.generating_model;
  EXPECT_TRUE(model.HasFeatures(FactorType::kOdom));
  EXPECT_EQ(model.FeatureWeightOf(FactorType::kOdom, Quantity::kSigma, 2,
                                  Feature::Parse("turn")),
            3.0);
  double shortest = 10.0, longest = 0.0;
  for (const Trajectory& t : data.trajectories) {
    for (std::size_t i = 1; i < t.ground_truth.size(); ++i) {
      const double d =
          t.ground_truth[i - 1].Between(t.ground_truth[i]).translation().norm();
      shortest = std::min(shortest, d);
      longest = std::max(longest, d);
    }
    for (Factor f : t.factors()) {
      if (f.type == FactorType::kGps) {
        ASSERT_TRUE(f.features.Get("quality").has_value());
        EXPECT_GE(*f.features.Get("quality"), 0.0);
        EXPECT_LT(*f.features.Get("quality"), 1.0);
      }
      const Eigen::Vector3d carried = f.noise.sigmas().head<3>();
      model.Apply(f);
      EXPECT_EQ(f.noise.sigmas().head<3>(), carried);
    }
  }
  EXPECT_GE(shortest, 0.5);
  EXPECT_LE(longest, 1.5);
  EXPECT_LT(shortest, 0.55);
  EXPECT_GT(longest, 1.45);
}

TEST(HeteroscedasticNav2d, WeightsOffKeepThePathsOfThePreset) {
  Nav2dOptions plain = H1(2, 50, 7);
  plain.odom_dist_weight = plain.odom_turn_weight = 0.0;
  plain.gps_quality_weight = 0.0;
  plain.step_length_spread = 0.0;
  Nav2dOptions d1 = Nav2dOptions::Preset("d1");
  d1.trajectories = 2;
  d1.steps = 50;
  d1.seed = 7;
  const Dataset a = GenerateNav2d(plain);
  const Dataset b = GenerateNav2d(d1);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(a.trajectories[k].ground_truth[49].translation(),
              b.trajectories[k].ground_truth[49].translation());
  }
  EXPECT_FALSE(a.generating_model.HasFeatures());
}

// Whitened by each factor's own σ(z), the ground-truth errors have unit
// variance in every component.
TEST(HeteroscedasticNav2d, WhitenedNoiseHasUnitVariance) {
  const Dataset data = GenerateNav2d(H1(5, 1000, 11));
  Eigen::Vector3d odom = Eigen::Vector3d::Zero(), gps = odom;
  double n_odom = 0, n_gps = 0;
  for (const Trajectory& t : data.trajectories) {
    for (const Factor& f : t.factors()) {
      const SE2& x0 = t.ground_truth[f.keys[0]];
      const SE2* x1 = f.arity() == 2 ? &t.ground_truth[f.keys[1]] : nullptr;
      const Eigen::Vector3d w = f.noise.Whiten(FactorError(f, x0, x1));
      (f.type == FactorType::kOdom ? odom : gps) += w.cwiseAbs2();
      (f.type == FactorType::kOdom ? n_odom : n_gps) += 1.0;
    }
  }
  for (int d = 0; d < 3; ++d) {
    EXPECT_NEAR(odom[d] / n_odom, 1.0, 0.05) << d;
    EXPECT_NEAR(gps[d] / n_gps, 1.0, 0.05) << d;
  }
}

TEST(FeatureMle, RecoversTheGeneratingWeights) {
  const Dataset data = GenerateNav2d(H1(20, 500, 5));
  ObservationModel start;
  start.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d(0.1, 0.1, 0.1)));
  start.Set(FactorType::kGps, DiagonalNoise(Eigen::Vector3d(1, 1, 0.1)));
  const ModelParameters parameters(kFeatureLearn, start);
  const ObservationModel mle =
      MaximumLikelihoodModel(data.trajectories, parameters);
  const Eigen::VectorXd got = parameters.ToVector(mle);
  const Eigen::VectorXd want = parameters.ToVector(data.generating_model);
  for (int k = 0; k < parameters.size(); ++k) {
    // 10⁴ factors per type: sampling error of a few percent.
    EXPECT_NEAR(got[k], want[k], 0.06 * std::abs(want[k]))
        << parameters.Name(k);
  }
}

TEST(FeatureMle, PlainModelsAreTheRmsAsBefore) {
  const Dataset data = GenerateNav2d(H1(3, 200, 6));
  ObservationModel start;
  start.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d(0.1, 0.1, 0.1)));
  start.Set(FactorType::kGps, DiagonalNoise(Eigen::Vector3d(1, 1, 0.1)));
  const ModelParameters plain({"odom.sigma", "gps.sigma"}, start);
  const ObservationModel mle = MaximumLikelihoodModel(data.trajectories, plain);
  double sum = 0.0, n = 0.0;
  for (const Trajectory& t : data.trajectories) {
    for (const Factor& f : t.factors()) {
      if (f.type != FactorType::kGps) continue;
      const double e = FactorError(f, t.ground_truth[f.keys[0]], nullptr)[0];
      sum += e * e;
      n += 1.0;
    }
  }
  EXPECT_DOUBLE_EQ(mle.Get(FactorType::kGps).sigmas()[0], std::sqrt(sum / n));
  EXPECT_FALSE(mle.HasFeatures());
}

}  // namespace
}  // namespace sigmad
