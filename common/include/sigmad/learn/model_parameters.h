// θ, the learned parameters: the sigmas of the learned factor types stacked
// in a fixed order (DESIGN.md §4: the paper's "square roots of the
// diagonal"). Maps θ to and from an ObservationModel.
#pragma once

#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "sigmad/data/trajectory.h"
#include "sigmad/graph/observation_model.h"

namespace sigmad {

class ModelParameters {
 public:
  // Throws InvalidArgumentError on an empty list, a repeated type or prior
  // (priors keep their sigmas).
  explicit ModelParameters(std::vector<FactorType> types);
  // The learnable types present in the trajectories, in FactorType order.
  static ModelParameters ForTrajectories(std::span<const Trajectory> runs);

  int size() const { return size_; }
  const std::vector<FactorType>& types() const { return types_; }
  FactorType TypeOf(int k) const { return type_of_[k]; }
  int ComponentOf(int k) const { return component_of_[k]; }
  // "odom.x", "gps.theta", ...
  std::string Name(int k) const;
  bool Contains(FactorType type) const;

  // Throws NotFoundError if the model lacks a type.
  Eigen::VectorXd ToVector(const ObservationModel& model) const;
  // Throws InvalidArgumentError if a sigma is not finite and > 0.
  ObservationModel ToModel(const Eigen::VectorXd& theta) const;

 private:
  std::vector<FactorType> types_;
  std::vector<FactorType> type_of_;
  std::vector<int> component_of_;
  int size_ = 0;
};

}  // namespace sigmad
