#include "sigmad/learn/mle.h"

#include <cmath>

#include "sigmad/error.h"

namespace sigmad {
namespace {

// Calls visit(k, e_d) for every learned component of every factor's error at
// the ground truth.
template <typename Visit>
void ForEachGroundTruthError(std::span<const Trajectory> runs,
                             const ModelParameters& parameters, Visit visit) {
  std::array<int, kNumFactorTypes> offset;
  offset.fill(-1);
  for (int k = parameters.size() - 1; k >= 0; --k) {
    offset[static_cast<int>(parameters.TypeOf(k))] = k;
  }
  for (const Trajectory& t : runs) {
    if (!t.has_ground_truth()) {
      throw InvalidArgumentError("trajectory '" + t.name +
                                 "' has no ground truth");
    }
    for (const Factor& f : t.factors()) {
      const int first = offset[static_cast<int>(f.type)];
      if (first < 0) continue;
      const SE2& x0 = t.ground_truth[f.keys[0]];
      const Vector3 e = FactorError(
          f, x0, f.arity() == 2 ? &t.ground_truth[f.keys[1]] : nullptr);
      for (int d = 0; d < f.dim(); ++d) visit(first + d, e[d]);
    }
  }
}

}  // namespace

ObservationModel MaximumLikelihoodSigmas(std::span<const Trajectory> runs,
                                         const ModelParameters& parameters) {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(parameters.size());
  Eigen::VectorXd count = Eigen::VectorXd::Zero(parameters.size());
  ForEachGroundTruthError(runs, parameters, [&](int k, double e) {
    sum[k] += e * e;
    count[k] += 1.0;
  });
  Eigen::VectorXd theta(parameters.size());
  for (int k = 0; k < parameters.size(); ++k) {
    if (count[k] == 0.0 || sum[k] == 0.0) {
      throw InvalidArgumentError("no nonzero " + parameters.Name(k) +
                                 " errors to estimate a sigma from");
    }
    theta[k] = std::sqrt(sum[k] / count[k]);
  }
  return parameters.ToModel(theta);
}

double MaximumLikelihoodScale(std::span<const Trajectory> runs,
                              const ObservationModel& model,
                              const ModelParameters& parameters) {
  const Eigen::VectorXd sigma = parameters.ToVector(model);
  double sum = 0.0;
  double count = 0.0;
  ForEachGroundTruthError(runs, parameters, [&](int k, double e) {
    sum += (e * e) / (sigma[k] * sigma[k]);
    count += 1.0;
  });
  return count > 0.0 ? std::sqrt(sum / count) : 1.0;
}

}  // namespace sigmad
