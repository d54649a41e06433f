#include "sigmad/graph/observation_model.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "sigmad/error.h"

namespace sigmad {
namespace {

std::string Name(FactorType type) { return std::string(FactorTypeName(type)); }

}  // namespace

const char* QuantityName(Quantity quantity) {
  switch (quantity) {
    case Quantity::kSigma:
      return "sigma";
    case Quantity::kBias:
      return "bias";
    case Quantity::kScale:
      return "scale";
    case Quantity::kRobust:
      return "robust";
  }
  return "unknown";
}

void ObservationModel::Set(FactorType type, const DiagonalNoise& noise) {
  if (noise.dim() != FactorDim(type)) {
    throw InvalidArgumentError(Name(type) + " needs " +
                               std::to_string(FactorDim(type)) +
                               " sigmas, got " + std::to_string(noise.dim()));
  }
  At(type).noise = noise;
}

const DiagonalNoise& ObservationModel::Get(FactorType type) const {
  const auto& noise = At(type).noise;
  if (!noise) {
    throw NotFoundError("the model has no sigmas for " + Name(type));
  }
  return *noise;
}

void ObservationModel::SetBias(FactorType type, double bias, int component) {
  if (!FactorTakesBias(type)) {
    throw InvalidArgumentError(
        Name(type) + " takes no bias (range, heading and bearing_range do)");
  }
  if (component < 0 || component >= FactorBiasDim(type)) {
    throw InvalidArgumentError(Name(type) + " has no bias component " +
                               std::to_string(component));
  }
  if (!std::isfinite(bias)) {
    throw InvalidArgumentError(Name(type) + " bias must be finite");
  }
  TypeModel& m = At(type);
  if (!m.bias) {  // declared together: the others 0 until set
    m.bias = 0.0;
    if (FactorBiasDim(type) == 2) m.scale = 0.0;  // see TypeModel
  }
  (component == 0 ? m.bias : m.scale) = bias;
}

void ObservationModel::SetScale(FactorType type, double scale) {
  if (!FactorTakesScale(type)) {
    throw InvalidArgumentError(Name(type) +
                               " takes no scale (odom and between do)");
  }
  if (!std::isfinite(scale) || scale <= 0.0) {
    std::ostringstream out;
    out << Name(type) << " scale must be finite and > 0, got " << scale;
    throw InvalidArgumentError(out.str());
  }
  At(type).scale = scale;
}

void ObservationModel::SetRobust(FactorType type, const RobustKernel& kernel) {
  if (std::string problem = kernel.Validate(); !problem.empty()) {
    throw InvalidArgumentError(Name(type) + ": " + problem);
  }
  At(type).robust = kernel;
}

void ObservationModel::SetFeatureWeight(FactorType type, Quantity q,
                                        int component, const Feature& feature,
                                        double weight) {
  const auto need = [&](bool ok, const std::string& why) {
    if (!ok) {
      throw InvalidArgumentError(Name(type) + "." + QuantityName(q) + "@" +
                                 feature.name() + ": " + why);
    }
  };
  const int components = q == Quantity::kSigma  ? FactorDim(type)
                         : q == Quantity::kBias ? FactorBiasDim(type)
                                                : 1;
  need(component >= 0 && (component < components || components == 0),
       "no such component");
  need(q != Quantity::kBias || FactorTakesBias(type), "the type takes no bias");
  need(q != Quantity::kScale || FactorTakesScale(type),
       "the type takes no scale");
  need(std::isfinite(weight), "the weight must be finite");
  const std::string problem = feature.CheckType(type);
  need(problem.empty(), problem);
  need(q != Quantity::kRobust || At(type).robust.enabled(),
       "the type has no robust kernel");
  // Terms in name order, as model files write them: a model read back
  // compares equal and sums its terms in the same order.
  std::vector<FeatureWeight>& terms = At(type).features[Slot(q, component)];
  const auto at =
      std::lower_bound(terms.begin(), terms.end(), feature.name(),
                       [](const FeatureWeight& t, const std::string& n) {
                         return t.feature.name() < n;
                       });
  if (at != terms.end() && at->feature == feature) {
    at->weight = weight;
    return;
  }
  terms.insert(at, {feature, weight});
}

std::span<const FeatureWeight> ObservationModel::Features(FactorType type,
                                                          Quantity q,
                                                          int component) const {
  if (q == Quantity::kScale && !FactorTakesScale(type)) return {};  // TypeModel
  return At(type).features[Slot(q, component)];
}

double ObservationModel::FeatureWeightOf(FactorType type, Quantity q,
                                         int component,
                                         const Feature& feature) const {
  for (const FeatureWeight& term : Features(type, q, component)) {
    if (term.feature == feature) return term.weight;
  }
  return 0.0;
}

bool ObservationModel::HasFeatures(FactorType type) const {
  for (const auto& terms : At(type).features) {
    if (!terms.empty()) return true;
  }
  return false;
}

bool ObservationModel::HasFeatures() const {
  for (FactorType type : kAllFactorTypes) {
    if (HasFeatures(type)) return true;
  }
  return false;
}

double ObservationModel::Terms(const std::vector<FeatureWeight>& terms,
                               const Factor& factor) {
  double sum = 0.0;
  for (const FeatureWeight& term : terms) {
    if (term.weight != 0.0) sum += term.weight * term.feature.Evaluate(factor);
  }
  return sum;
}

void ObservationModel::Apply(Factor& factor) const {
  const TypeModel& m = At(factor.type);
  if (!m.noise) return;
  factor.noise = *m.noise;
  factor.bias = m.bias.value_or(0.0);
  // A type of two bias components keeps the second in the scale's slot.
  const bool two_biases = FactorBiasDim(factor.type) == 2;
  if (two_biases) factor.set_bias_component(1, m.scale.value_or(0.0));
  factor.scale = two_biases ? 1.0 : m.scale.value_or(1.0);
  factor.set_robust(m.robust);
  if (!HasFeatures(factor.type)) return;
  // q(z) = q₀ exp(Σ wⱼ fⱼ(z)), β(z) = β₀ + Σ wⱼ fⱼ(z) (DESIGN.md §4a).
  Eigen::VectorXd sigmas = m.noise->SigmasVector();
  for (int d = 0; d < sigmas.size(); ++d) {
    if (!m.features[d].empty())
      sigmas[d] *= std::exp(Terms(m.features[d], factor));
  }
  factor.noise = DiagonalNoise(sigmas);
  const auto& f = m.features;
  factor.bias += Terms(f[Slot(Quantity::kBias, 0)], factor);
  if (two_biases) {
    factor.set_bias_component(
        1,
        factor.bias_component(1) + Terms(f[Slot(Quantity::kBias, 1)], factor));
  } else {
    factor.scale *= std::exp(Terms(f[Slot(Quantity::kScale, 0)], factor));
  }
  if (const auto& r = f[Slot(Quantity::kRobust, 0)]; !r.empty()) {
    RobustKernel kernel = factor.robust();
    kernel.c *= std::exp(Terms(r, factor));
    factor.set_robust(kernel);
  }
}

void ObservationModel::Apply(FactorGraph& graph) const {
  for (std::size_t i = 0; i < graph.size(); ++i) Apply(graph[i]);
}

bool ObservationModel::operator==(const ObservationModel& other) const {
  for (int i = 0; i < kNumFactorTypes; ++i) {
    const TypeModel& a = types_[i];
    const TypeModel& b = other.types_[i];
    if (a.noise.has_value() != b.noise.has_value()) return false;
    if (a.noise && a.noise->sigmas() != b.noise->sigmas()) return false;
    if (a.bias != b.bias || a.scale != b.scale || !(a.robust == b.robust)) {
      return false;
    }
    for (std::size_t q = 0; q < a.features.size(); ++q) {
      if (a.features[q].size() != b.features[q].size()) return false;
      for (std::size_t j = 0; j < a.features[q].size(); ++j) {
        const FeatureWeight& x = a.features[q][j];
        const FeatureWeight& y = b.features[q][j];
        if (!(x.feature == y.feature) || x.weight != y.weight) return false;
      }
    }
  }
  return true;
}

}  // namespace sigmad
