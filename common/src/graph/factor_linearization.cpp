#include "sigmad/graph/factor_linearization.h"

#include <cmath>

namespace sigmad {
namespace {

// ρ(r) from r² = ‖Σ^{-1/2} e‖²; without a kernel exactly ½r², so that
// Gaussian models give the same bits as a plain least-squares cost.
double Cost(const RobustKernel& robust, double r2) {
  return robust.enabled() ? robust.Cost(std::sqrt(r2)) : 0.5 * r2;
}

}  // namespace

WhitenedFactor LinearizeFactor(const Factor& factor, const SE2& x0,
                               const SE2* x1) {
  WhitenedFactor out;
  Matrix3 J0, J1;
  const bool binary = factor.arity() == 2;
  const Vector3 e = FactorError(factor, x0, x1, &J0, binary ? &J1 : nullptr);
  Vector3 row_scale = factor.noise.inv_sigmas();  // Σ^{-1/2}
  const double r2 = row_scale.cwiseProduct(e).squaredNorm();
  out.cost = Cost(factor.robust, r2);
  if (factor.robust.enabled()) {
    row_scale *= std::sqrt(factor.robust.Weight(std::sqrt(r2)));  // √w
  }
  out.b = row_scale.cwiseProduct(e);
  out.A0.noalias() = row_scale.asDiagonal() * J0;
  if (binary) out.A1.noalias() = row_scale.asDiagonal() * J1;
  return out;
}

Eigen::Matrix<double, 6, 1> FactorCostGradient(const Factor& factor,
                                               const SE2& x0, const SE2* x1,
                                               double* cost) {
  const WhitenedFactor w = LinearizeFactor(factor, x0, x1);
  if (cost) *cost = w.cost;
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  g.head<3>() = w.A0.transpose() * w.b;
  if (factor.arity() == 2) g.tail<3>() = w.A1.transpose() * w.b;
  return g;
}

double FactorCost(const Factor& factor, const SE2& x0, const SE2* x1) {
  const Vector3 e = FactorError(factor, x0, x1);
  return Cost(factor.robust, factor.noise.SquaredMahalanobis(e));
}

}  // namespace sigmad
