// An observation model: per factor type that has one, its sigmas and, where
// declared, a measurement bias (range, heading), a translation scale (odom,
// between) and a robust kernel (DESIGN.md §2). It is what sigmad learns;
// applying it evaluates it into every factor of a type it names (priors keep
// their own sigmas unless named). A type the model declares no bias, scale
// or kernel for gets bias 0, scale 1 and no kernel.
#pragma once

#include <array>
#include <optional>

#include "sigmad/graph/factor.h"
#include "sigmad/graph/factor_graph.h"
#include "sigmad/graph/noise_model.h"
#include "sigmad/graph/robust_kernel.h"

namespace sigmad {

class ObservationModel {
 public:
  // Throws InvalidArgumentError if the sigmas' dimension does not match the
  // factor type's.
  void Set(FactorType type, const DiagonalNoise& noise);
  bool Has(FactorType type) const { return At(type).noise.has_value(); }
  // Throws NotFoundError if the type has no sigmas here.
  const DiagonalNoise& Get(FactorType type) const;

  // Throw InvalidArgumentError for a type that takes no such correction
  // (FactorTakesBias / FactorTakesScale), a non-finite value, a scale ≤ 0
  // or a kernel that fails Validate().
  void SetBias(FactorType type, double bias);
  void SetScale(FactorType type, double scale);
  void SetRobust(FactorType type, const RobustKernel& kernel);
  std::optional<double> Bias(FactorType type) const { return At(type).bias; }
  std::optional<double> Scale(FactorType type) const { return At(type).scale; }
  const RobustKernel& Robust(FactorType type) const { return At(type).robust; }

  // Evaluates the model into the factor if it names the factor's type.
  void Apply(Factor& factor) const;
  void Apply(FactorGraph& graph) const;

  bool operator==(const ObservationModel& other) const;

 private:
  struct TypeModel {
    std::optional<DiagonalNoise> noise;
    std::optional<double> bias;
    std::optional<double> scale;
    RobustKernel robust;
  };
  const TypeModel& At(FactorType type) const {
    return types_[static_cast<int>(type)];
  }
  TypeModel& At(FactorType type) { return types_[static_cast<int>(type)]; }

  std::array<TypeModel, kNumFactorTypes> types_;
};

}  // namespace sigmad
