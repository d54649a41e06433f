// The one place a factor's error becomes least squares (DESIGN.md §4a): its
// error with the model's corrections (factor.h), whitened by its sigmas and
// reweighted by its robust kernel. iSAM2, the batch solver, the normal
// equations and every cost function call these, so that a kernel or a new
// correction is applied the same everywhere.
#pragma once

#include "sigmad/graph/factor.h"

namespace sigmad {

// A factor linearized at (x0, x1): with r = ‖Σ^{-1/2} e‖ and the IRLS weight
// w = ρ′(r)/r, A₀ = √w Σ^{-1/2} J₀, A₁ = √w Σ^{-1/2} J₁ (binary only) and
// b = √w Σ^{-1/2} e. Aᵀb is the exact gradient of ρ(r); AᵀA its Gauss-Newton
// Hessian. Rows past dim() are 0.
struct WhitenedFactor {
  Matrix3 A0 = Matrix3::Zero();
  Matrix3 A1 = Matrix3::Zero();
  Vector3 b = Vector3::Zero();
  double cost = 0.0;  // ρ(r)
};

WhitenedFactor LinearizeFactor(const Factor& factor, const SE2& x0,
                               const SE2* x1);

// The exact gradient of ρ at (x0, x1): [A₀ᵀb; A₁ᵀb] (the second half 0 for
// a unary factor); `cost`, if given, gets ρ.
Eigen::Matrix<double, 6, 1> FactorCostGradient(const Factor& factor,
                                               const SE2& x0, const SE2* x1,
                                               double* cost = nullptr);

// ρ(‖Σ^{-1/2} e(x0, x1)‖): ½‖e‖²_Σ without a kernel.
double FactorCost(const Factor& factor, const SE2& x0, const SE2* x1);

}  // namespace sigmad
