#include "sigmad/graph/observation_model.h"

#include <string>

#include "sigmad/error.h"

namespace sigmad {

void ObservationModel::Set(FactorType type, const DiagonalNoise& noise) {
  if (noise.dim() != FactorDim(type)) {
    throw InvalidArgumentError(std::string(FactorTypeName(type)) + " needs " +
                               std::to_string(FactorDim(type)) +
                               " sigmas, got " + std::to_string(noise.dim()));
  }
  noise_[static_cast<int>(type)] = noise;
}

const DiagonalNoise& ObservationModel::Get(FactorType type) const {
  const auto& noise = noise_[static_cast<int>(type)];
  if (!noise) {
    throw NotFoundError("the model has no sigmas for " +
                        std::string(FactorTypeName(type)));
  }
  return *noise;
}

void ObservationModel::Apply(Factor& factor) const {
  if (const auto& noise = noise_[static_cast<int>(factor.type)]) {
    factor.noise = *noise;
  }
}

void ObservationModel::Apply(FactorGraph& graph) const {
  for (std::size_t i = 0; i < graph.size(); ++i) Apply(graph[i]);
}

bool ObservationModel::operator==(const ObservationModel& other) const {
  for (int i = 0; i < kNumFactorTypes; ++i) {
    if (noise_[i].has_value() != other.noise_[i].has_value()) return false;
    if (noise_[i] && noise_[i]->sigmas() != other.noise_[i]->sigmas()) {
      return false;
    }
  }
  return true;
}

}  // namespace sigmad
