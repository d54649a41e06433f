#include "sigmad/graph/factor_type.h"

namespace sigmad {

std::string_view FactorTypeName(FactorType type) {
  switch (type) {
    case FactorType::kOdom:
      return "odom";
    case FactorType::kBetween:
      return "between";
    case FactorType::kGps:
      return "gps";
    case FactorType::kGpsXy:
      return "gps_xy";
    case FactorType::kPrior:
      return "prior";
    case FactorType::kRange:
      return "range";
    case FactorType::kHeading:
      return "heading";
    case FactorType::kBearingRange:
      return "bearing_range";
    case FactorType::kOdom3:
      return "odom3";
    case FactorType::kBetween3:
      return "between3";
    case FactorType::kGps3:
      return "gps3";
    case FactorType::kPrior3:
      return "prior3";
    case FactorType::kGpsXyz:
      return "gps_xyz";
    case FactorType::kAltitude:
      return "altitude";
    case FactorType::kGravity:
      return "gravity";
  }
  return "unknown";
}

std::string_view FactorComponentName(FactorType type, int d) {
  if (FactorDim(type) == 1) return "sigma";
  if (type == FactorType::kBearingRange) {
    return d == 0 ? "bearing" : d == 1 ? "range" : "?";
  }
  if (type == FactorType::kGravity) {
    return d == 0 ? "roll" : d == 1 ? "pitch" : "?";
  }
  if (FactorIs3d(type)) {
    static constexpr std::string_view kPose3[6] = {"x",  "y",  "z",
                                                   "rx", "ry", "rz"};
    return d >= 0 && d < FactorDim(type) ? kPose3[d] : "?";
  }
  static constexpr std::string_view kPose[3] = {"x", "y", "theta"};
  return d >= 0 && d < 3 ? kPose[d] : "?";
}

std::string_view FactorBiasName(FactorType type, int d) {
  if (FactorBiasDim(type) == 2) {
    return d == 0 ? "bias_bearing" : d == 1 ? "bias_range" : "?";
  }
  return "bias";
}

std::optional<FactorType> ParseFactorType(std::string_view name) {
  for (FactorType type : kAllFactorTypes) {
    if (FactorTypeName(type) == name) return type;
  }
  return std::nullopt;
}

}  // namespace sigmad
