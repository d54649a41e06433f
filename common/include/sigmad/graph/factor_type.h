// The kinds of factor (DESIGN.md §2). A noise model maps each learned type to
// its sigmas; factors of one type share them.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace sigmad {

enum class FactorType : std::uint8_t {
  kOdom,  // between consecutive poses: e = Log(z⁻¹ ∘ xᵢ⁻¹ ∘ xⱼ)
  kBetween,  // the same between any two poses (loop closures)
  kGps,      // full-pose absolute measurement: e = Log(z⁻¹ ∘ xᵢ)
  kGpsXy,    // position-only absolute measurement: e = tᵢ − z
  kPrior,    // full-pose anchor with fixed sigmas, never learned
};

inline constexpr int kNumFactorTypes = 5;
inline constexpr std::array<FactorType, kNumFactorTypes> kAllFactorTypes = {
    FactorType::kOdom, FactorType::kBetween, FactorType::kGps,
    FactorType::kGpsXy, FactorType::kPrior};

// "odom", "between", "gps", "gps_xy", "prior".
std::string_view FactorTypeName(FactorType type);
std::optional<FactorType> ParseFactorType(std::string_view name);

// Number of keys (1 or 2) and error dimension (2 or 3).
constexpr int FactorArity(FactorType type) {
  return type == FactorType::kOdom || type == FactorType::kBetween ? 2 : 1;
}
constexpr int FactorDim(FactorType type) {
  return type == FactorType::kGpsXy ? 2 : 3;
}

}  // namespace sigmad
