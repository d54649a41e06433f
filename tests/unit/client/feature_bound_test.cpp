// The Cramér-Rao bound of a feature model (cli/reproduce/feature_bound.h)
// against the spread of the maximum-likelihood estimate over many training sets
// drawn from the same model (nav2d h1, whose φ is known): the MLE is efficient,
// so the two must agree, and the bound must shrink as 1/√N.
#include "cli/reproduce/feature_bound.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sigmad/data/nav2d.h"
#include "sigmad/learn/mle.h"
#include "sigmad/learn/model_parameters.h"

namespace sigmad::cli {
namespace {

const std::map<std::string, std::vector<std::string>> kFeatures = {
    {"odom", {"dist", "turn"}}, {"gps", {"quality"}}};
const std::vector<std::string> kLearn = {"odom.sigma", "odom.sigma@dist",
                                         "odom.sigma@turn", "gps.sigma",
                                         "gps.sigma@quality"};

Dataset H1(int trajectories, int steps, std::uint64_t seed) {
  Nav2dOptions o = Nav2dOptions::Preset("h1");
  o.trajectories = trajectories;
  o.steps = steps;
  o.seed = seed;
  return GenerateNav2d(o);
}

TEST(FeatureBound, TheMleSpreadsAsTheBoundSays) {
  const Dataset first = H1(5, 100, 1);
  const FeatureBoundSummary bound =
      FeatureModelBound(first, first.generating_model, kFeatures, 0.1, 2000, 1);
  ASSERT_EQ(bound.relative_std.size(), 15u);
  // The MLE of 40 training sets of the same size.
  ObservationModel unit;
  unit.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d::Ones()));
  unit.Set(FactorType::kGps, DiagonalNoise(Eigen::Vector3d::Ones()));
  const ModelParameters phi(kLearn, unit);
  const Eigen::VectorXd truth = phi.ToVector(first.generating_model);
  Eigen::VectorXd sum_sq = Eigen::VectorXd::Zero(phi.size());
  const int kSets = 40;
  for (int s = 0; s < kSets; ++s) {
    const Dataset train = H1(5, 100, 100 + s);
    const Eigen::VectorXd v =
        phi.ToVector(MaximumLikelihoodModel(train.trajectories, phi));
    for (int k = 0; k < phi.size(); ++k) {
      // σ₀ on the log scale the bound is on; a weight relative to itself.
      const bool weight = phi.Name(k).find('@') != std::string::npos;
      const double e =
          weight ? (v[k] - truth[k]) / truth[k] : std::log(v[k] / truth[k]);
      sum_sq[k] += e * e;
    }
  }
  for (int k = 0; k < phi.size(); ++k) {
    const double spread = std::sqrt(sum_sq[k] / kSets);
    const double predicted = bound.relative_std.at(phi.Name(k));
    // 40 draws estimate a standard deviation to ~±11 % (1σ).
    EXPECT_GT(spread, 0.6 * predicted) << phi.Name(k);
    EXPECT_LT(spread, 1.45 * predicted) << phi.Name(k);
  }
}

TEST(FeatureBound, FourTimesTheDataHalvesTheBound) {
  const Dataset small = H1(5, 100, 2);
  const Dataset large = H1(20, 100, 2);
  const FeatureBoundSummary a =
      FeatureModelBound(small, small.generating_model, kFeatures, 0.1, 2000, 1);
  const FeatureBoundSummary b =
      FeatureModelBound(large, large.generating_model, kFeatures, 0.1, 2000, 1);
  for (const auto& [name, std_small] : a.relative_std) {
    EXPECT_NEAR(b.relative_std.at(name) / std_small, 0.5, 0.06) << name;
  }
  // And the chance that every coefficient lands within 10 % grows.
  EXPECT_GT(b.p_all_within, a.p_all_within + 0.3);
  EXPECT_LT(b.median_largest_error, a.median_largest_error);
}

}  // namespace
}  // namespace sigmad::cli
