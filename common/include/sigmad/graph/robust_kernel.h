// Robust kernels (M-estimators) on a factor's whitened error norm
// r = ‖Σ^{-1/2} e‖. The cost of a factor is ρ(r) instead of r²/2; the
// smoother minimizes it by iteratively reweighted least squares: at each
// linearization the whitened rows are scaled by √w(r), w(r) = ρ′(r)/r, so
// the gradient w JᵀΣ⁻¹e is exact (Zhang, "Parameter estimation techniques",
// 1997, §4; GTSAM's noiseModel::Robust does the same).
//   none    ρ = r²/2                                   w = 1
//   huber   ρ = r²/2 (r ≤ c), c r − c²/2               w = 1, c/r
//   cauchy  ρ = c²/2 · log(1 + r²/c²)                  w = 1/(1 + r²/c²)
//   tukey   ρ = c²/6 · (1 − (1 − r²/c²)³) (r ≤ c), c²/6  w = (1 − r²/c²)², 0
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace sigmad {

enum class RobustKind : std::uint8_t { kNone, kHuber, kCauchy, kTukey };

// "none", "huber", "cauchy", "tukey".
std::string_view RobustKindName(RobustKind kind);
std::optional<RobustKind> ParseRobustKind(std::string_view name);

struct RobustKernel {
  RobustKind kind = RobustKind::kNone;
  double c = 0.0;  // threshold in whitened units (ignored by kNone)

  static RobustKernel None() { return {}; }
  static RobustKernel Make(RobustKind kind, double c);

  // An empty string when usable (c finite and > 0 unless kNone).
  std::string Validate() const;
  bool enabled() const { return kind != RobustKind::kNone; }

  // ρ(r) and w(r) = ρ′(r)/r for r ≥ 0.
  double Cost(double r) const;
  double Weight(double r) const;

  bool operator==(const RobustKernel&) const = default;
};

}  // namespace sigmad
