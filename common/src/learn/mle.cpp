#include "sigmad/learn/mle.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "sigmad/error.h"
#include "sigmad/graph/bearing_range_factor.h"
#include "sigmad/graph/factor_linearization.h"

namespace sigmad {
namespace {

// θ of `parameters` from their base, with the defaults of a model that does
// not give an entry: σ = 1, β = 0, s = 1 (a kernel's c must be given).
Eigen::VectorXd StartingPoint(const ModelParameters& parameters) {
  Eigen::VectorXd theta(parameters.size());
  const ObservationModel& base = parameters.base();
  for (int k = 0; k < parameters.size(); ++k) {
    const FactorType type = parameters.TypeOf(k);
    if (parameters.IsWeight(k)) {
      theta[k] = base.FeatureWeightOf(type, parameters.QuantityOf(k),
                                      parameters.ComponentOf(k),
                                      *parameters.entry(k).feature);
      continue;
    }
    switch (parameters.QuantityOf(k)) {
      case Quantity::kSigma:
        theta[k] = base.Has(type)
                       ? base.Get(type).sigmas()[parameters.ComponentOf(k)]
                       : 1.0;
        break;
      case Quantity::kBias:
        theta[k] = base.Bias(type, parameters.ComponentOf(k)).value_or(0.0);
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

// The truth of landmark l of `t`; throws InvalidArgumentError if unknown.
const Vector2& LandmarkTruth(const Trajectory& t, int l) {
  const TrajectoryLandmark& landmark = t.landmarks()[l];
  if (!landmark.truth) {
    throw InvalidArgumentError("trajectory '" + t.name + "': landmark " +
                               std::to_string(landmark.key) +
                               " has no truth to fit the model at");
  }
  return *landmark.truth;
}

// A factor's variables at the ground truth, in its trajectory's space:
// SE(2) poses (or a landmark read as a pose at it) x0, x1, or SE(3) poses
// y0, y1 (x1, y1 null for a unary factor).
struct TruthPoses {
  const SE2* x0 = nullptr;
  const SE2* x1 = nullptr;
  const SE3* y0 = nullptr;
  const SE3* y1 = nullptr;

  // The error of `f` there; rows past its dim() are 0.
  Vector6 Error(const Factor& f) const {
    if (y0) return FactorError(f, *y0, y1);
    Vector6 e = Vector6::Zero();
    e.head<3>() = FactorError(f, *x0, x1);
    return e;
  }
};

// Calls visit(factor, truth) for every factor of a type with an entry in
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
      const bool binary = f.arity() == 2;
      if (t.is_se3()) {
        visit(f,
              TruthPoses{.y0 = &t.ground_truth3[f.keys[0]],
                         .y1 = binary ? &t.ground_truth3[f.keys[1]] : nullptr});
        continue;
      }
      const SE2& x0 = t.ground_truth[f.keys[0]];
      if (const int l = t.LandmarkOf(f); l >= 0) {
        const SE2 landmark = PointAsPose(LandmarkTruth(t, l));
        visit(f, TruthPoses{.x0 = &x0, .x1 = &landmark});
        continue;
      }
      visit(f, TruthPoses{.x0 = &x0,
                          .x1 = binary ? &t.ground_truth[f.keys[1]] : nullptr});
    }
  }
}

// Whether a type's error at the ground truth needs the truth's heading
// (all but position fixes, ranges and altitudes do).
bool NeedsHeading(FactorType type) {
  return type != FactorType::kGpsXy && type != FactorType::kRange &&
         type != FactorType::kGpsXyz && type != FactorType::kAltitude;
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
      runs, parameters, model, [&](Factor f, const TruthPoses& at) {
        for (int k = 0; k < m; ++k) {
          if (parameters.TypeOf(k) != f.type || parameters.IsWeight(k)) {
            continue;
          }
          // The measured translation z and the true one.
          const auto add_scale = [&](const auto& z, const auto& truth) {
            num[k] += heading ? z.dot(truth) : z.norm() * truth.norm();
            den[k] += z.squaredNorm();
          };
          if (parameters.QuantityOf(k) == Quantity::kBias) {
            const int d = parameters.ComponentOf(k);
            f.set_bias_component(d, 0.0);
            num[k] -= at.Error(f)[d];
            den[k] += 1.0;
          } else if (parameters.QuantityOf(k) != Quantity::kScale) {
            continue;
          } else if (at.y0) {
            add_scale(f.pose3_z().translation(),
                      at.y0->Between(*at.y1).translation());
          } else {
            add_scale(f.z.translation(), at.x0->Between(*at.x1).translation());
          }
        }
      });
  for (int k = 0; k < m; ++k) {
    const Quantity q = parameters.QuantityOf(k);
    if ((q != Quantity::kBias && q != Quantity::kScale) ||
        parameters.IsWeight(k)) {
      continue;
    }
    if (den[k] == 0.0) {
      throw InvalidArgumentError("no " + parameters.Name(k) +
                                 " measurements to estimate it from");
    }
    (*theta)[k] = num[k] / den[k];
  }
}

// The fitted entries of one quantity's feature model (its plain value and
// its weights) for each quantity with a fitted weight on a sigma or a bias.
std::vector<std::vector<int>> FeatureGroups(const ModelParameters& parameters,
                                            const std::vector<bool>& fitted) {
  std::vector<std::vector<int>> groups;
  const auto same = [&](int a, int b) {
    return parameters.TypeOf(a) == parameters.TypeOf(b) &&
           parameters.QuantityOf(a) == parameters.QuantityOf(b) &&
           parameters.ComponentOf(a) == parameters.ComponentOf(b);
  };
  for (int k = 0; k < parameters.size(); ++k) {
    const Quantity q = parameters.QuantityOf(k);
    if (!fitted[k] || !parameters.IsWeight(k) ||
        (q != Quantity::kSigma && q != Quantity::kBias)) {
      continue;
    }
    const auto known = std::find_if(groups.begin(), groups.end(),
                                    [&](auto& g) { return same(g[0], k); });
    if (known != groups.end()) continue;
    std::vector<int> group;
    for (int j = 0; j < parameters.size(); ++j) {
      if (fitted[j] && same(j, k)) group.push_back(j);
    }
    groups.push_back(std::move(group));
  }
  return groups;
}

// One Newton (Fisher-scoring) step on one quantity's entries, in the
// coordinates log σ₀ and w of a sigma's model, β₀ and w of a bias's, with
// xᵢ = ∂(log σᵢ or βᵢ)/∂coordinates (1 or fⱼ(zᵢ)):
//   σ: maximize Σᵢ −log σᵢ − eᵢ²/(2σᵢ²): score Σᵢ xᵢ (eᵢ²/σᵢ² − 1),
//      Fisher information 2 Σᵢ xᵢxᵢᵀ;
//   β: minimize Σᵢ (eᵢ + xᵢᵀδ)², linear: one step −(Σ xxᵀ)⁻¹ Σ x e is
//      exact.
// Returns the largest step.
double FeatureStep(std::span<const Trajectory> runs,
                   const ModelParameters& parameters,
                   const std::vector<int>& group, Eigen::VectorXd* theta) {
  const int n = static_cast<int>(group.size());
  const bool bias = parameters.QuantityOf(group[0]) == Quantity::kBias;
  const int d = parameters.ComponentOf(group[0]);
  Eigen::VectorXd score = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd info = Eigen::MatrixXd::Zero(n, n);
  const ObservationModel model = parameters.ToModel(*theta);
  ForEachGroundTruthFactor(
      runs, parameters, model, [&](const Factor& f, const TruthPoses& at) {
        if (f.type != parameters.TypeOf(group[0])) return;
        const double e = at.Error(f)[d];
        const double sigma = f.noise.sigmas()[d];
        Eigen::VectorXd x(n);
        for (int g = 0; g < n; ++g) {
          const int k = group[g];
          x[g] = parameters.IsWeight(k)
                     ? parameters.entry(k).feature->Evaluate(f)
                     : 1.0;
        }
        score += x * (bias ? -e : e * e / (sigma * sigma) - 1.0);
        info.noalias() += (bias ? 1.0 : 2.0) * x * x.transpose();
      });
  const Eigen::VectorXd step = info.ldlt().solve(score);
  if (!step.allFinite()) {
    throw InvalidArgumentError("the features of " + parameters.Name(group[0]) +
                               " do not vary enough to fit their weights");
  }
  for (int g = 0; g < n; ++g) {
    const int k = group[g];
    (*theta)[k] = parameters.Positive(k) ? (*theta)[k] * std::exp(step[g])
                                         : (*theta)[k] + step[g];
  }
  return step.lpNorm<Eigen::Infinity>();
}

// Each feature model's maximum-likelihood fit, after the plain estimates.
void FitFeatureModels(std::span<const Trajectory> runs,
                      const ModelParameters& parameters,
                      const std::vector<bool>& fitted, Eigen::VectorXd* theta) {
  constexpr int kMaxSteps = 50;
  constexpr double kConverged = 1e-10;
  for (const std::vector<int>& group : FeatureGroups(parameters, fitted)) {
    for (int step = 0; step < kMaxSteps; ++step) {
      if (FeatureStep(runs, parameters, group, theta) < kConverged) break;
    }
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
    const Quantity q = parameters.QuantityOf(k);
    fitted[k] = q != Quantity::kRobust &&
                !(parameters.IsWeight(k) && q == Quantity::kScale) &&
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
      runs, parameters, corrected, [&](const Factor& f, const TruthPoses& at) {
        const Vector6 e = at.Error(f);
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
  if (parameters.HasWeights()) {
    FitFeatureModels(runs, parameters, fitted, &theta);
  }
  return parameters.ToModel(theta);
}

double MaximumLikelihoodScale(std::span<const Trajectory> runs,
                              const ObservationModel& model,
                              const ModelParameters& parameters) {
  double sum = 0.0;
  double count = 0.0;
  ForEachGroundTruthFactor(runs, parameters, model,
                           [&](const Factor& f, const TruthPoses& at) {
                             if (!parameters.Contains(f.type)) return;
                             const Vector6 e = at.Error(f);
                             for (int d = 0; d < f.dim(); ++d) {
                               const double s = f.noise.sigmas()[d];
                               sum += (e[d] * e[d]) / (s * s);
                               count += 1.0;
                             }
                           });
  return count > 0.0 ? std::sqrt(sum / count) : 1.0;
}

}  // namespace sigmad
