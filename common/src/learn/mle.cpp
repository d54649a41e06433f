#include "sigmad/learn/mle.h"

#include <algorithm>
#include <cmath>

#include "sigmad/error.h"

namespace sigmad {
namespace {

// θ of `parameters` from their base, with the defaults of a model that does
// not give an entry: σ = 1, β = 0, s = 1 (a kernel's c must be given).
Eigen::VectorXd StartingPoint(const ModelParameters& parameters) {
  Eigen::VectorXd theta(parameters.size());
  const ObservationModel& base = parameters.base();
  for (int k = 0; k < parameters.size(); ++k) {
    const FactorType type = parameters.TypeOf(k);
    switch (parameters.QuantityOf(k)) {
      case Quantity::kSigma:
        theta[k] = base.Has(type)
                       ? base.Get(type).sigmas()[parameters.ComponentOf(k)]
                       : 1.0;
        break;
      case Quantity::kBias:
        theta[k] = base.Bias(type).value_or(0.0);
        break;
      case Quantity::kScale:
        theta[k] = base.Scale(type).value_or(1.0);
        break;
      case Quantity::kRobust:
        theta[k] = base.Robust(type).c;
        break;
    }
  }
  return theta;
}

// Calls visit(factor, x0, x1) for every factor of a type with an entry in
// `parameters`, evaluated under `model`, at the ground truth.
template <typename Visit>
void ForEachGroundTruthFactor(std::span<const Trajectory> runs,
                              const ModelParameters& parameters,
                              const ObservationModel& model, Visit visit) {
  std::array<bool, kNumFactorTypes> learned{};
  for (int k = 0; k < parameters.size(); ++k) {
    learned[static_cast<int>(parameters.TypeOf(k))] = true;
  }
  for (const Trajectory& t : runs) {
    if (!t.has_ground_truth()) {
      throw InvalidArgumentError("trajectory '" + t.name +
                                 "' has no ground truth");
    }
    for (Factor f : t.factors()) {
      if (!learned[static_cast<int>(f.type)]) continue;
      model.Apply(f);
      const SE2& x0 = t.ground_truth[f.keys[0]];
      visit(f, x0, f.arity() == 2 ? &t.ground_truth[f.keys[1]] : nullptr);
    }
  }
}

// Whether a type's error at the ground truth needs the truth's heading
// (all but position fixes and ranges do).
bool NeedsHeading(FactorType type) {
  return type != FactorType::kGpsXy && type != FactorType::kRange;
}

// β = −mean of the bias-free errors; s = Σ z·Δ / Σ |z|² over the measured
// and true translations (Σ |z||Δ| / Σ |z|² without a heading truth, where
// Δ's frame is unknown).
void FitCorrections(std::span<const Trajectory> runs,
                    const ModelParameters& parameters, bool heading,
                    Eigen::VectorXd* theta) {
  const int m = parameters.size();
  Eigen::VectorXd num = Eigen::VectorXd::Zero(m);
  Eigen::VectorXd den = Eigen::VectorXd::Zero(m);
  const ObservationModel model = parameters.ToModel(*theta);
  ForEachGroundTruthFactor(
      runs, parameters, model, [&](Factor f, const SE2& x0, const SE2* x1) {
        for (int k = 0; k < m; ++k) {
          if (parameters.TypeOf(k) != f.type) continue;
          if (parameters.QuantityOf(k) == Quantity::kBias) {
            f.bias = 0.0;
            num[k] -= FactorError(f, x0, x1)[0];
            den[k] += 1.0;
          } else if (parameters.QuantityOf(k) == Quantity::kScale) {
            const Vector2 truth = x0.Between(*x1).translation();
            num[k] += heading ? f.z.translation().dot(truth)
                              : f.z.translation().norm() * truth.norm();
            den[k] += f.z.translation().squaredNorm();
          }
        }
      });
  for (int k = 0; k < m; ++k) {
    const Quantity q = parameters.QuantityOf(k);
    if (q != Quantity::kBias && q != Quantity::kScale) continue;
    if (den[k] == 0.0) {
      throw InvalidArgumentError("no " + parameters.Name(k) +
                                 " measurements to estimate it from");
    }
    (*theta)[k] = num[k] / den[k];
  }
}

}  // namespace

ObservationModel MaximumLikelihoodModel(std::span<const Trajectory> runs,
                                        const ModelParameters& parameters,
                                        std::vector<std::string>* kept) {
  const bool heading =
      std::all_of(runs.begin(), runs.end(),
                  [](const Trajectory& t) { return t.ground_truth_heading; });
  // What has no closed form here keeps its starting value.
  std::vector<bool> fitted(parameters.size(), true);
  for (int k = 0; k < parameters.size(); ++k) {
    fitted[k] = parameters.QuantityOf(k) != Quantity::kRobust &&
                (heading || parameters.QuantityOf(k) == Quantity::kScale ||
                 !NeedsHeading(parameters.TypeOf(k)));
    if (!fitted[k] && kept) kept->push_back(parameters.Name(k));
  }
  const Eigen::VectorXd start = StartingPoint(parameters);
  Eigen::VectorXd theta = start;
  FitCorrections(runs, parameters, heading, &theta);
  for (int k = 0; k < parameters.size(); ++k) {
    if (!fitted[k]) theta[k] = start[k];
  }
  // The sigmas: the RMS of each component with the fitted corrections.
  const int m = parameters.size();
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(m);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(m);
  const ObservationModel corrected = parameters.ToModel(theta);
  ForEachGroundTruthFactor(
      runs, parameters, corrected,
      [&](const Factor& f, const SE2& x0, const SE2* x1) {
        const Vector3 e = FactorError(f, x0, x1);
        for (int k = 0; k < m; ++k) {
          if (parameters.TypeOf(k) != f.type || !parameters.IsSigma(k)) {
            continue;
          }
          const double ed = e[parameters.ComponentOf(k)];
          sum[k] += ed * ed;
          count[k] += 1.0;
        }
      });
  for (int k = 0; k < m; ++k) {
    if (!parameters.IsSigma(k) || !fitted[k]) continue;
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
  double sum = 0.0;
  double count = 0.0;
  ForEachGroundTruthFactor(runs, parameters, model,
                           [&](const Factor& f, const SE2& x0, const SE2* x1) {
                             if (!parameters.Contains(f.type)) return;
                             const Vector3 e = FactorError(f, x0, x1);
                             for (int d = 0; d < f.dim(); ++d) {
                               const double s = f.noise.sigmas()[d];
                               sum += (e[d] * e[d]) / (s * s);
                               count += 1.0;
                             }
                           });
  return count > 0.0 ? std::sqrt(sum / count) : 1.0;
}

}  // namespace sigmad
