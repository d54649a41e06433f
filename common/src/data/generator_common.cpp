#include "data/generator_common.h"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace sigmad {

std::string GeneratedTrajectoryName(int k) {
  char name[32];
  std::snprintf(name, sizeof(name), "traj-%03d", k);
  return name;
}

std::string CheckRunSizes(int trajectories, int steps) {
  if (trajectories < 1) {
    return "trajectories must be >= 1, got " + std::to_string(trajectories);
  }
  if (steps < 1) {
    return "steps (poses per trajectory) must be >= 1, got " +
           std::to_string(steps);
  }
  return {};
}

std::string CheckSigmas(const char* field,
                        const Eigen::Ref<const Eigen::VectorXd>& sigmas) {
  for (int i = 0; i < sigmas.size(); ++i) {
    if (!std::isfinite(sigmas[i]) || sigmas[i] <= 0.0) {
      std::ostringstream out;
      out << field << "[" << i << "] must be finite and > 0, got " << sigmas[i];
      return out.str();
    }
  }
  return {};
}

Vector6 ScaledNormal(Rng& rng, const Vector6& sigmas) {
  Vector6 n;
  for (int i = 0; i < 6; ++i) n[i] = sigmas[i] * rng.Normal();
  return n;
}

Eigen::Vector3d ScaledNormal(Rng& rng, const Eigen::Vector3d& sigmas) {
  // Sequenced statements, not one expression: the draw order is fixed.
  const double nx = rng.Normal();
  const double ny = rng.Normal();
  const double nt = rng.Normal();
  return {sigmas.x() * nx, sigmas.y() * ny, sigmas.z() * nt};
}

// Gamma(shape, 1) for shape ≥ 1 by Marsaglia and Tsang, "A simple method
// for generating gamma variables" (ACM TOMS 26(3), 2000): x ~ N(0, 1),
// v = (1 + c x)³, accept d v with the squeeze test, else the log test.
double Gamma(Rng& rng, double shape) {
  const double d = shape - 1.0 / 3.0;
  const double c = 1.0 / std::sqrt(9.0 * d);
  while (true) {
    const double x = rng.Normal();
    double v = 1.0 + c * x;
    if (v <= 0.0) continue;
    v = v * v * v;
    const double u = rng.Uniform();
    const double x2 = x * x;
    if (u < 1.0 - 0.0331 * x2 * x2) return d * v;
    if (std::log(u) < 0.5 * x2 + d * (1.0 - v + std::log(v))) return d * v;
  }
}

// Student-t with `dof` > 2 degrees of freedom scaled to unit variance:
// t √((ν−2)/ν) with t = z / √(χ²/ν), i.e. z √((ν−2)/χ²), where z ~ N(0, 1) is
// drawn first and χ² = 2 Gamma(ν/2) after it.
double UnitStudentT(Rng& rng, double dof) {
  const double z = rng.Normal();
  const double chi2 = 2.0 * Gamma(rng, 0.5 * dof);
  return z * std::sqrt((dof - 2.0) / chi2);
}

}  // namespace sigmad
