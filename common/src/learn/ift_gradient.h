// Sensitivities of the smoothed trajectory to θ by the implicit function
// theorem (internal to learn/gradient.cpp).
//
// At the optimum x̂(θ), h(x̂, θ) = Σᵢ gᵢ(x̂, θ) = 0, gᵢ the exact gradient
// of factor i's cost ρ(‖Σ^{-1/2} eᵢ‖) (factor_linearization.h). So
//   dx̂/dθₖ = −H⁻¹ ∂h/∂θₖ = H⁻¹ bₖ,  bₖ = −Σ_{i of θₖ's type} ∂gᵢ/∂θₖ,
// with H the exact Hessian ∂h/∂x at x̂ (Gauss-Newton's when that is not
// positive definite). For a sigma without a kernel ∂gᵢ/∂σ_d is analytic,
// −2σ_d⁻³ Jᵢ[d]ᵀ eᵢ[d]; for a bias, a scale, a kernel's threshold and a
// sigma under a kernel it is a central difference of gᵢ in θₖ alone, one
// factor at a time (DESIGN.md §4a). The tracking residual of pose t moves
// by J_r_x δₜ (PoseTrackingResidual).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "sigmad/data/trajectory.h"
#include "sigmad/graph/observation_model.h"
#include "sigmad/learn/model_parameters.h"
#include "sigmad/linear/sparse_cholesky.h"

namespace sigmad {

class IftSensitivity {
 public:
  // Factors H(x̂) once. Throws IndeterminateSystemError if H is singular.
  IftSensitivity(const Trajectory& trajectory, const ObservationModel& model,
                 const ModelParameters& parameters, const Values& estimate,
                 const Eigen::Vector3d& residual_weights);

  // S = ∂r/∂θ (3T × m): one solve per parameter.
  Eigen::MatrixXd Jacobian();
  // Sᵀr by the adjoint: v = H⁻¹ (∂r/∂x̂)ᵀ r, (Sᵀr)ₖ = bₖᵀ v; one solve.
  Eigen::VectorXd AdjointGradient();

 private:
  Eigen::VectorXd residual_;    // r, 3T
  std::vector<Matrix3> J_r_x_;  // √w ⊙ ∂rₜ/∂x̂ₜ per pose
  Eigen::MatrixXd b_;           // bₖ as columns, 3T × m
  SparseCholesky cholesky_;
};

}  // namespace sigmad
