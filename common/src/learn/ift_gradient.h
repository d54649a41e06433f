// Sensitivities of the smoothed trajectory to the sigmas by the implicit
// function theorem (internal to learn/gradient.cpp).
//
// At the optimum x̂(θ), h(x̂, θ) = Σᵢ Jᵢᵀ Wᵢ eᵢ = 0 with Wᵢ = diag(σ⁻²) of
// factor i's type. For θₖ = σ_d of type τ, ∂Wᵢ/∂θₖ = −2σ_d⁻³ E_dd for the
// factors of type τ, so
//   dx̂/dθₖ = −H⁻¹ ∂h/∂θₖ = H⁻¹ bₖ,  bₖ = Σ_{i ∈ τ} Jᵢ[d]ᵀ 2σ_d⁻³ eᵢ[d],
// with the Gauss-Newton H = JᵀWJ at x̂. The tracking residual of pose t,
// rₜ = Log(x_gt,t⁻¹ x̂ₜ), moves by Jr⁻¹(rₜ) δₜ.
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
  std::vector<Matrix3> J_r_x_;  // Jr⁻¹(rₜ) per pose
  Eigen::MatrixXd b_;           // bₖ as columns, 3T × m
  SparseCholesky cholesky_;
};

}  // namespace sigmad
