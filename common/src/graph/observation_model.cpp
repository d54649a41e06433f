#include "sigmad/graph/observation_model.h"

#include <cmath>
#include <sstream>
#include <string>

#include "sigmad/error.h"

namespace sigmad {
namespace {

std::string Name(FactorType type) { return std::string(FactorTypeName(type)); }

}  // namespace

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

void ObservationModel::SetBias(FactorType type, double bias) {
  if (!FactorTakesBias(type)) {
    throw InvalidArgumentError(Name(type) +
                               " takes no bias (range and heading do)");
  }
  if (!std::isfinite(bias)) {
    throw InvalidArgumentError(Name(type) + " bias must be finite");
  }
  At(type).bias = bias;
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

void ObservationModel::Apply(Factor& factor) const {
  const TypeModel& m = At(factor.type);
  if (!m.noise) return;
  factor.noise = *m.noise;
  factor.bias = m.bias.value_or(0.0);
  factor.scale = m.scale.value_or(1.0);
  factor.robust = m.robust;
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
  }
  return true;
}

}  // namespace sigmad
