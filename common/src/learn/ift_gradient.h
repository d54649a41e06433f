// Sensitivities of the smoothed trajectory to θ by the implicit function
// theorem (internal to learn/gradient.cpp).
//
// At the optimum x̂(θ), h(x̂, θ) = Σᵢ gᵢ(x̂, θ) = 0, gᵢ the exact gradient
// of factor i's cost ρ(‖Σ^{-1/2} eᵢ‖) (factor_linearization.h). So
//   dx̂/dθₖ = −H⁻¹ ∂h/∂θₖ = H⁻¹ bₖ,  bₖ = −Σ_{i of θₖ's type} ∂gᵢ/∂θₖ,
// with H the exact Hessian ∂h/∂x at x̂ (Gauss-Newton's when that is not
// positive definite). gᵢ depends on θ only through factor i's own
// quantities qᵢ (its σ, β, s, c as the model evaluates them for it,
// DESIGN.md §4a), so ∂gᵢ/∂θₖ = (∂gᵢ/∂qᵢ)(∂qᵢ/∂θₖ): the first is computed
// once per factor and quantity — analytic for a sigma without a kernel,
// −2σ_d⁻³ Jᵢ[d]ᵀ eᵢ[d]; a central difference of gᵢ in qᵢ alone otherwise —
// and the second is a scalar (ModelParameters::Chain: qᵢ/q₀ for a plain
// entry, qᵢ fⱼ(zᵢ) for a feature weight). The cost per factor does not grow
// with the number of factors that share a weight. The tracking residual of
// pose t moves by J_r_x δₜ (PoseTrackingResidual). Landmarks (2D points)
// are unknowns of x̂ beside the poses; the residual is the poses' only.
// Poses of either space (SE(2): 3 per pose, SE(3): 6), the same code with
// blocks of the variables' dimensions.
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
  using Vector12 = Eigen::Matrix<double, 12, 1>;
  // −∂gᵢ/∂qᵢ of one factor and one of its quantities, on the variables at
  // tangent offsets o0 (a pose, dim0 entries: 3 or 6) and o1 (dim1 entries:
  // 3 or 6 for a pose, 2 for a landmark; binary only): b = [b₀; b₁], b₁
  // from entry dim0.
  struct Piece {
    std::size_t o0 = 0, o1 = 0;
    int dim0 = 3;
    int dim1 = 3;
    bool binary = false;
    Vector12 b = Vector12::Zero();
  };
  // A pose's share of the tracking residual: its tangent offset in x̂ and
  // dimension, and √w ⊙ ∂rₜ/∂x̂ₜ (the top-left dim × dim).
  struct PoseResidual {
    std::size_t offset = 0;
    int dim = 3;
    Matrix6 J = Matrix6::Zero();
  };
  // θₖ's share of a piece: bₖ += chain · piece.b.
  struct Term {
    int k = 0;
    int piece = 0;
    double chain = 0.0;
  };
  void FactorHessian(const FactorGraph& graph, const Values& estimate);
  void TrackingResidual(const Trajectory& trajectory, const Values& estimate,
                        const Eigen::Vector3d& residual_weights);
  void AddFactorPieces(const Factor& f, const Values& estimate,
                       const ModelParameters& parameters,
                       const Eigen::VectorXd& theta);
  template <typename Pose>
  void AddPoseResiduals(const Trajectory& trajectory, const Values& estimate,
                        const Eigen::Vector3d& residual_weights);
  Eigen::MatrixXd RightHandSides() const;

  int m_ = 0;
  Eigen::Index dim_ = 0;             // x̂'s tangent dimension
  Eigen::VectorXd residual_;         // r, 3T or 6T
  std::vector<PoseResidual> poses_;  // by pose
  std::vector<Piece> pieces_;
  std::vector<Term> terms_;
  SparseCholesky cholesky_;
};

}  // namespace sigmad
