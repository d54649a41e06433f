// The LEO baseline (Sodhi et al., "LEO: Learning Energy-based Models in
// Factor Graph Optimization", CoRL 2021) as the paper ran it: parameters are
// precisions w = σ⁻² (clipped ≥ 1e-4), and the energy-based loss
//   L(w) = (1/|D|) Σⱼ [E(w, xʲ_gt) − (1/S) Σₛ E(w, xʲₛ)] + l2 ‖w‖²,
// E(w, x) = 0.5 Σᵢ Σ_d w_d eᵢd(x)², with S samples xʲₛ from the smoother's
// Gaussian posterior at w, treated as constants. Its gradient is
//   ∂L/∂w_k = (1/|D|) Σⱼ 0.5 [Σᵢ eᵢd(x_gt)² − (1/S) Σₛ Σᵢ eᵢd(xₛ)²] + 2 l2 w_k.
#pragma once

#include <cstdint>

#include "sigmad/learn/tracking_loss.h"

namespace sigmad {

struct LeoOptions {
  int samples = 10;             // per trajectory
  double l2 = 1e-3;             // weight of l2 ‖w‖²
  double min_precision = 1e-4;  // clip of w
  std::uint64_t seed = 0;       // sampling stream; vary per iteration
};

struct LeoGradient {
  double loss = 0.0;
  Eigen::VectorXd gradient;  // ∂L/∂w
  TrajectoryErrors smoothed;
  TrajectoryErrors online;
};

// `precision` is w in the order of problem.parameters.
LeoGradient ComputeLeoGradient(const LearningProblem& problem,
                               const Eigen::VectorXd& precision,
                               const LeoOptions& options, ThreadPool& pool,
                               LearningWorkspace& workspace);

}  // namespace sigmad
