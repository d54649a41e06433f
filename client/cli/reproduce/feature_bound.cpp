#include "cli/reproduce/feature_bound.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "sigmad/data/random.h"
#include "sigmad/error.h"
#include "sigmad/graph/feature.h"
#include "sigmad/learn/model_parameters.h"

namespace sigmad::cli {
namespace {

// One factor type's block: its features, the bound's covariance of
// (log σ₀, w₁, ...) (one for every component) and the true φ by component.
struct Block {
  FactorType type = FactorType::kOdom;
  std::vector<std::string> features;
  Eigen::MatrixXd covariance;
  Eigen::MatrixXd lower;               // its Cholesky factor, to draw from it
  std::vector<Eigen::VectorXd> truth;  // (σ₀, w₁, ...) by component
};

// (2 Σᵢ xᵢxᵢᵀ)⁻¹ over the factors of `type` in `train`.
Eigen::MatrixXd BoundCovariance(const Dataset& train, FactorType type,
                                const std::vector<Feature>& features) {
  const auto n = static_cast<Eigen::Index>(features.size() + 1);
  Eigen::MatrixXd information = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd x(n);
  for (const Trajectory& t : train.trajectories) {
    for (const Factor& f : t.factors()) {
      if (f.type != type) continue;
      x[0] = 1.0;
      for (std::size_t j = 0; j < features.size(); ++j) {
        x[static_cast<Eigen::Index>(j) + 1] = features[j].Evaluate(f);
      }
      information.noalias() += 2.0 * x * x.transpose();
    }
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(information);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() ||
      ldlt.vectorD().minCoeff() <= 0.0) {
    throw InvalidArgumentError("the training set does not determine the " +
                               std::string(FactorTypeName(type)) +
                               " feature model (singular information)");
  }
  return ldlt.solve(Eigen::MatrixXd::Identity(n, n));
}

Block MakeBlock(const Dataset& train, const ObservationModel& truth,
                const std::string& type_name,
                const std::vector<std::string>& feature_names) {
  Block b;
  const std::optional<FactorType> type = ParseFactorType(type_name);
  if (!type) throw InvalidArgumentError("unknown factor type " + type_name);
  b.type = *type;
  b.features = feature_names;
  std::vector<Feature> features;
  std::vector<std::string> learn = {type_name + ".sigma"};
  for (const std::string& name : feature_names) {
    features.push_back(Feature::Parse(name));
    learn.push_back(type_name + ".sigma@" + name);
  }
  b.covariance = BoundCovariance(train, *type, features);
  b.lower = b.covariance.llt().matrixL();
  const ModelParameters phi(learn, truth);
  const Eigen::VectorXd v = phi.ToVector(truth);
  // ToVector lists each quantity's components together: σ₀ of every
  // component, then the first feature's weights, ...
  const int dim = FactorDim(*type);
  for (int c = 0; c < dim; ++c) {
    Eigen::VectorXd beta(static_cast<Eigen::Index>(features.size() + 1));
    for (Eigen::Index j = 0; j < beta.size(); ++j) beta[j] = v[j * dim + c];
    b.truth.push_back(beta);
  }
  return b;
}

// The largest relative error of one draw of an efficient estimator.
double LargestError(const std::vector<Block>& blocks, Rng& rng) {
  double largest = 0.0;
  for (const Block& b : blocks) {
    for (int c = 0; c < FactorDim(b.type); ++c) {
      Eigen::VectorXd n(b.lower.rows());
      for (Eigen::Index j = 0; j < n.size(); ++j) n[j] = rng.Normal();
      const Eigen::VectorXd delta = b.lower * n;
      largest = std::max(largest, std::abs(std::expm1(delta[0])));
      for (Eigen::Index j = 1; j < delta.size(); ++j) {
        largest = std::max(largest, std::abs(delta[j] / b.truth[c][j]));
      }
    }
  }
  return largest;
}

}  // namespace

FeatureBoundSummary FeatureModelBound(
    const Dataset& train, const ObservationModel& truth,
    const std::map<std::string, std::vector<std::string>>& features,
    double tolerance, int draws, std::uint64_t seed) {
  std::vector<Block> blocks;
  for (const auto& [type, names] : features) {
    blocks.push_back(MakeBlock(train, truth, type, names));
  }
  FeatureBoundSummary out;
  for (const Block& b : blocks) {
    for (int c = 0; c < FactorDim(b.type); ++c) {
      const std::string sigma = std::string(FactorTypeName(b.type)) + "." +
                                std::string(FactorComponentName(b.type, c));
      out.relative_std[sigma] = std::sqrt(b.covariance(0, 0));
      for (std::size_t j = 0; j < b.features.size(); ++j) {
        const auto k = static_cast<Eigen::Index>(j) + 1;
        out.relative_std[sigma + "@" + b.features[j]] =
            std::sqrt(b.covariance(k, k)) / std::abs(b.truth[c][k]);
      }
    }
  }
  Rng rng(seed);
  std::vector<double> largest(static_cast<std::size_t>(draws));
  int within = 0;
  for (double& l : largest) {
    l = LargestError(blocks, rng);
    within += l <= tolerance;
  }
  std::nth_element(largest.begin(), largest.begin() + draws / 2, largest.end());
  out.p_all_within = static_cast<double>(within) / draws;
  out.median_largest_error = largest[static_cast<std::size_t>(draws / 2)];
  return out;
}

}  // namespace sigmad::cli
