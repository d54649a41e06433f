#include "sigmad/graph/noise_model.h"

#include <cmath>
#include <sstream>

#include "sigmad/error.h"

namespace sigmad {

std::string DiagonalNoise::Validate(const Eigen::VectorXd& sigmas) {
  if (sigmas.size() < 1 || sigmas.size() > kMaxDim) {
    return "a noise model needs 1 to 6 sigmas, got " +
           std::to_string(sigmas.size());
  }
  for (Eigen::Index i = 0; i < sigmas.size(); ++i) {
    if (!std::isfinite(sigmas[i]) || sigmas[i] <= 0.0) {
      std::ostringstream out;
      out << "sigma " << i << " must be finite and > 0, got " << sigmas[i];
      return out.str();
    }
  }
  return {};
}

DiagonalNoise::DiagonalNoise(const Eigen::VectorXd& sigmas) {
  if (std::string problem = Validate(sigmas); !problem.empty()) {
    throw InvalidArgumentError(problem);
  }
  sigmas_.setZero();
  sigmas_.head(sigmas.size()) = sigmas;
}

DiagonalNoise DiagonalNoise::Isotropic(int dim, double sigma) {
  return DiagonalNoise(Eigen::VectorXd::Constant(dim, sigma));
}

}  // namespace sigmad
