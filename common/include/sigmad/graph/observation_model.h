// An observation model: the sigmas of each factor type that has them. It is
// the parameter θ that sigmad learns; applying it rewrites the noise of every
// factor of a type it names (priors keep their own sigmas unless named).
#pragma once

#include <array>
#include <optional>

#include "sigmad/graph/factor.h"
#include "sigmad/graph/factor_graph.h"
#include "sigmad/graph/noise_model.h"

namespace sigmad {

class ObservationModel {
 public:
  // Throws InvalidArgumentError if the sigmas' dimension does not match the
  // factor type's.
  void Set(FactorType type, const DiagonalNoise& noise);
  bool Has(FactorType type) const {
    return noise_[static_cast<int>(type)].has_value();
  }
  // Throws NotFoundError if the type has no sigmas here.
  const DiagonalNoise& Get(FactorType type) const;

  // Sets the factor's noise if this model names its type.
  void Apply(Factor& factor) const;
  void Apply(FactorGraph& graph) const;

  bool operator==(const ObservationModel& other) const;

 private:
  std::array<std::optional<DiagonalNoise>, kNumFactorTypes> noise_;
};

}  // namespace sigmad
