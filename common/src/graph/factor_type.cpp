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
  }
  return "unknown";
}

std::optional<FactorType> ParseFactorType(std::string_view name) {
  for (FactorType type : kAllFactorTypes) {
    if (FactorTypeName(type) == name) return type;
  }
  return std::nullopt;
}

}  // namespace sigmad
