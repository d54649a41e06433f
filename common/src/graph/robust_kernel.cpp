#include "sigmad/graph/robust_kernel.h"

#include <array>
#include <cmath>
#include <sstream>

#include "sigmad/error.h"

namespace sigmad {
namespace {

constexpr std::array<RobustKind, 4> kKinds = {
    RobustKind::kNone, RobustKind::kHuber, RobustKind::kCauchy,
    RobustKind::kTukey};

}  // namespace

std::string_view RobustKindName(RobustKind kind) {
  switch (kind) {
    case RobustKind::kNone:
      return "none";
    case RobustKind::kHuber:
      return "huber";
    case RobustKind::kCauchy:
      return "cauchy";
    case RobustKind::kTukey:
      return "tukey";
  }
  return "unknown";
}

std::optional<RobustKind> ParseRobustKind(std::string_view name) {
  for (RobustKind kind : kKinds) {
    if (RobustKindName(kind) == name) return kind;
  }
  return std::nullopt;
}

RobustKernel RobustKernel::Make(RobustKind kind, double c) {
  RobustKernel kernel{kind, kind == RobustKind::kNone ? 0.0 : c};
  if (std::string problem = kernel.Validate(); !problem.empty()) {
    throw InvalidArgumentError(problem);
  }
  return kernel;
}

std::string RobustKernel::Validate() const {
  if (kind == RobustKind::kNone || (std::isfinite(c) && c > 0.0)) return {};
  std::ostringstream out;
  out << RobustKindName(kind) << " kernel threshold c must be finite and > 0, "
      << "got " << c;
  return out.str();
}

double RobustKernel::Cost(double r) const {
  const double r2 = r * r;
  switch (kind) {
    case RobustKind::kNone:
      return 0.5 * r2;
    case RobustKind::kHuber:
      return r <= c ? 0.5 * r2 : c * r - 0.5 * c * c;
    case RobustKind::kCauchy:
      return 0.5 * c * c * std::log1p(r2 / (c * c));
    case RobustKind::kTukey: {
      if (r >= c) return c * c / 6.0;
      const double u = 1.0 - r2 / (c * c);
      return c * c / 6.0 * (1.0 - u * u * u);
    }
  }
  return 0.5 * r2;
}

double RobustKernel::Weight(double r) const {
  switch (kind) {
    case RobustKind::kNone:
      return 1.0;
    case RobustKind::kHuber:
      return r <= c ? 1.0 : c / r;
    case RobustKind::kCauchy:
      return 1.0 / (1.0 + r * r / (c * c));
    case RobustKind::kTukey: {
      if (r >= c) return 0.0;
      const double u = 1.0 - r * r / (c * c);
      return u * u;
    }
  }
  return 1.0;
}

}  // namespace sigmad
