// The gradient of the tracking loss through the incremental smoother, behind
// one interface (DESIGN.md §4):
//   kFd         the paper's forward differences: column k of Sʲ is
//               (rʲ(θ + τₖeₖ) − rʲ(θ)) / τₖ, one extra replay per parameter
//               and trajectory, τₖ relative to θₖ;
//   kFdCentral  the same with ±τₖ;
//   kIft        the implicit-function-theorem gradient at the smoother's
//               output x̂: at an optimum h(x̂, θ) = Jᵀ W(θ) e(x̂) = 0, so
//               dx̂/dθₖ = −H⁻¹ Jᵀ (∂W/∂θₖ) e with H = JᵀWJ; one sparse
//               factorization per trajectory and no extra replay. With the
//               adjoint v = H⁻¹ (∂r/∂x̂)ᵀ r the gradient is one solve; S
//               (for Levenberg-Marquardt) costs one solve per parameter.
// Replays run in parallel on the pool; results are reduced in a fixed order,
// so they are bit-identical for any thread count.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "sigmad/learn/tracking_loss.h"

namespace sigmad {

enum class GradientMethod { kFd, kFdCentral, kIft };

const char* GradientMethodName(GradientMethod method);
std::optional<GradientMethod> ParseGradientMethod(const std::string& name);

struct GradientOptions {
  GradientMethod method = GradientMethod::kFd;
  // τₖ = relative_step · θₖ.
  double relative_step = 1e-4;
  // Also return the Gauss-Newton pieces SᵀS and Sᵀr (for LM).
  bool want_jacobian = false;
  // Extra full relinearizations of the smoother after each replay, so that
  // x̂ is a converged optimum (tests of the IFT; 0 in training).
  int polish_iterations = 0;

  std::string Validate() const;
};

struct GradientResult {
  double loss = 0.0;         // L(θ)
  Eigen::VectorXd gradient;  // ∂L/∂θ
  // With want_jacobian: the tracking part as 0.5‖R‖² with R = [rʲ/√|D|],
  // so jtj = (1/|D|) Σ SʲᵀSʲ and jtr = (1/|D|) Σ Sʲᵀrʲ (regularization not
  // included; LearningProblem::Regularization adds it).
  Eigen::MatrixXd jtj;
  Eigen::VectorXd jtr;
  TrajectoryErrors smoothed;  // accuracy at θ, means over trajectories
  TrajectoryErrors online;
  int replays = 0;
};

// Throws InvalidArgumentError for bad options or a problem that fails
// Check(); kIft needs LossMode::kSmoothed.
GradientResult ComputeGradient(const LearningProblem& problem,
                               const Eigen::VectorXd& theta,
                               const GradientOptions& options, ThreadPool& pool,
                               LearningWorkspace& workspace);

}  // namespace sigmad
