// The nav2d generator (DESIGN.md §5): smooth planar robot runs in the region
// x ∈ [−50, 50], y ∈ [0, 50] of LEO's nav2d data, with odometry between
// consecutive poses and a full-pose gps on every pose, all measured with
// the sigmas of a preset (or of the caller's choice).
//
// Deterministic from the seed: trajectory k's path comes from
// Rng::ForStream(seed, k, 0) and its measurement noise from
// Rng::ForStream(seed, k, 1), so a dataset with other sigmas (or more
// trajectories, or more steps) has the same ground-truth paths, and the
// data of N steps is the first N steps of the data of more.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "sigmad/data/dataset.h"

namespace sigmad {

// The region the paths stay in, and how they are made.
inline constexpr double kNav2dXMin = -50.0;
inline constexpr double kNav2dXMax = 50.0;
inline constexpr double kNav2dYMin = 0.0;
inline constexpr double kNav2dYMax = 50.0;
// Length of every step: pose t+1 = pose t ∘ SE2(kNav2dStepLength, 0, ωₜ).
inline constexpr double kNav2dStepLength = 1.0;
// Bound of the heading rate |ωₜ| in rad per step (turning radius ≥ 2.9 m):
// rarely reached while wandering, used when steering back from the border.
inline constexpr double kNav2dMaxTurnRate = 0.35;

struct Nav2dOptions {
  std::string preset = "d1";
  int trajectories = 1;
  int steps = 100;  // poses per trajectory
  std::uint64_t seed = 0;
  Eigen::Vector3d odom_sigmas{0.1, 0.1, 0.1};
  Eigen::Vector3d gps_sigmas{1.0, 1.0, 0.1};

  // An empty string if the options are usable, else what to change.
  std::string Validate() const;

  // The presets (DESIGN.md §5), LEO's two fixed-covariance sets:
  //   "d1": odom (0.1, 0.1, 0.1), gps (1, 1, 0.1)
  //   "d2": odom (1, 2, 0.1),     gps (2, 1, 0.1)
  // Throws InvalidArgumentError naming the known presets on another name.
  static Nav2dOptions Preset(const std::string& name);
  // "d1", "d2".
  static std::vector<std::string> PresetNames();
};

// Trajectories "traj-000", "traj-001", ...; step 0 holds gps(0), step t ≥ 1
// holds odom(t−1, t) then gps(t), with
//   odom z = (xₜ₋₁⁻¹ ∘ xₜ) ∘ Exp(n), n ~ N(0, diag σ²_odom),
//   gps  z = xₜ ∘ Exp(n),            n ~ N(0, diag σ²_gps),
// each factor's noise the generating sigmas, which generating_model holds
// too. Throws InvalidArgumentError with options.Validate()'s message.
Dataset GenerateNav2d(const Nav2dOptions& options);

}  // namespace sigmad
