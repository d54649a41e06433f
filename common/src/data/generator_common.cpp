#include "data/generator_common.h"

#include <cmath>
#include <sstream>

namespace sigmad {

std::string CheckSigmas(const char* field, const Eigen::Vector3d& sigmas) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(sigmas[i]) || sigmas[i] <= 0.0) {
      std::ostringstream out;
      out << field << "[" << i << "] must be finite and > 0, got " << sigmas[i];
      return out.str();
    }
  }
  return {};
}

Eigen::Vector3d ScaledNormal(Rng& rng, const Eigen::Vector3d& sigmas) {
  // Sequenced statements, not one expression: the draw order is fixed.
  const double nx = rng.Normal();
  const double ny = rng.Normal();
  const double nt = rng.Normal();
  return {sigmas.x() * nx, sigmas.y() * ny, sigmas.z() * nt};
}

}  // namespace sigmad
