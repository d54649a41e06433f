#include "sigmad/learn/model_parameters.h"

#include <algorithm>

#include "sigmad/error.h"

namespace sigmad {

ModelParameters::ModelParameters(std::vector<FactorType> types)
    : types_(std::move(types)) {
  if (types_.empty()) {
    throw InvalidArgumentError("nothing to learn: no factor type given");
  }
  for (std::size_t i = 0; i < types_.size(); ++i) {
    if (types_[i] == FactorType::kPrior) {
      throw InvalidArgumentError("prior sigmas are fixed, not learned");
    }
    if (std::count(types_.begin(), types_.end(), types_[i]) > 1) {
      throw InvalidArgumentError(std::string(FactorTypeName(types_[i])) +
                                 " is listed twice");
    }
    for (int d = 0; d < FactorDim(types_[i]); ++d) {
      type_of_.push_back(types_[i]);
      component_of_.push_back(d);
    }
  }
  size_ = static_cast<int>(type_of_.size());
}

ModelParameters ModelParameters::ForTrajectories(
    std::span<const Trajectory> runs) {
  std::vector<FactorType> present;
  for (FactorType type : kAllFactorTypes) {
    if (type == FactorType::kPrior) continue;
    const bool used = std::any_of(runs.begin(), runs.end(), [&](const auto& t) {
      return std::any_of(t.factors().begin(), t.factors().end(),
                         [&](const Factor& f) { return f.type == type; });
    });
    if (used) present.push_back(type);
  }
  return ModelParameters(present);
}

std::string ModelParameters::Name(int k) const {
  static constexpr const char* kComponents[3] = {"x", "y", "theta"};
  return std::string(FactorTypeName(type_of_[k])) + "." +
         kComponents[component_of_[k]];
}

bool ModelParameters::Contains(FactorType type) const {
  return std::find(types_.begin(), types_.end(), type) != types_.end();
}

Eigen::VectorXd ModelParameters::ToVector(const ObservationModel& model) const {
  Eigen::VectorXd theta(size_);
  for (int k = 0; k < size_; ++k) {
    theta[k] = model.Get(type_of_[k]).sigmas()[component_of_[k]];
  }
  return theta;
}

ObservationModel ModelParameters::ToModel(const Eigen::VectorXd& theta) const {
  if (theta.size() != size_) {
    throw InvalidArgumentError("expected " + std::to_string(size_) +
                               " sigmas, got " + std::to_string(theta.size()));
  }
  ObservationModel model;
  int k = 0;
  for (FactorType type : types_) {
    const int dim = FactorDim(type);
    model.Set(type, DiagonalNoise(theta.segment(k, dim)));
    k += dim;
  }
  return model;
}

}  // namespace sigmad
