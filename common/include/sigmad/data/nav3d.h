// The nav3d generator: nav2d (nav2d.h) lifted to three dimensions. A drone
// flies a smooth 6-dof path in the box x ∈ [−50, 50], y ∈ [0, 50], z ∈
// [5, 35] m: 1 m per step along its body x axis, turning at a bounded rate
// ω (a mean-reverting random walk, steered back from the walls as nav2d's),
// climbing and descending at a flight-path angle γ (a mean-reverting walk,
// steered back from the floor and the ceiling), banked into its turns:
//   yaw ψₜ₊₁ = ψₜ + ωₜ, pitch θ = −γ (the nose along the velocity),
//   roll φ = kNav3dBank · ω,  R = Rz(ψ) Ry(θ) Rx(φ),
//   tₜ₊₁ = tₜ + (cos γ cos ψ, cos γ sin ψ, sin γ).
// It measures odom3 between consecutive poses on every step and a full-pose
// gps3 on pose 0 and every gps_every-th pose after it:
//   odom3 z = (xₜ₋₁⁻¹ ∘ xₜ) ∘ Exp(n), n ~ N(0, diag σ²_odom),
//   gps3  z = xₜ ∘ Exp(n),            n ~ N(0, diag σ²_gps),
// the six components ρ then φ (x y z rx ry rz), which is the chart of the
// factors' errors (between3_factor.h, pose3_factor.h): the errors at the
// ground truth are the normal draws themselves.
//
// Deterministic from the seed, as nav2d: trajectory k's path from
// Rng::ForStream(seed, k, 0), its noise from Rng::ForStream(seed, k, 1).
// The misspecification options are nav2d's (Nav2dMisspecification), in 3D:
// the odometry's translation scaled by (1 + b) and its yaw turned by d
// before the noise; the gps noise AR(1) in time and/or Student-t.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sigmad/data/dataset.h"
#include "sigmad/lie/matrix_aliases.h"

namespace sigmad {

inline constexpr double kNav3dXMin = -50.0;
inline constexpr double kNav3dXMax = 50.0;
inline constexpr double kNav3dYMin = 0.0;
inline constexpr double kNav3dYMax = 50.0;
inline constexpr double kNav3dZMin = 5.0;
inline constexpr double kNav3dZMax = 35.0;
// Roll per unit of turn rate (rad per rad/step): |ω| ≤ 0.35 banks ≤ 0.53.
inline constexpr double kNav3dBank = 1.5;
// Bound of the flight-path angle |γ| (rad).
inline constexpr double kNav3dMaxClimb = 0.3;

struct Nav3dOptions {
  std::string preset = "d1";
  int trajectories = 1;
  int steps = 100;  // poses per trajectory
  std::uint64_t seed = 0;
  int gps_every = 5;  // a gps3 on pose 0 and every gps_every-th pose
  Vector6 odom_sigmas =
      (Vector6() << 0.05, 0.05, 0.05, 0.01, 0.01, 0.02).finished();
  Vector6 gps_sigmas = (Vector6() << 1.0, 1.0, 1.5, 0.05, 0.05, 0.1).finished();
  // Noise beyond the Gaussian model, as nav2d's fields (nav2d.h); none at
  // their zero defaults.
  Nav2dMisspecification misspecification;

  // The presets:
  //   "d1":  the sigmas above, well specified;
  //   "mis": the same sigmas, odometry with a scale bias b = 0.1 and a
  //          yaw drift d = 0.02 rad per step, gps noise AR(1) with ρ = 0.9
  //          and Student-t with ν = 3 (the strengths at which the sigmas
  //          the smoother needs part from the maximum-likelihood ones:
  //          with b = 0.05, d = 0.01 fd tests 4.9 % better than the MLE,
  //          here 7.3 %; reproduce --nav3d).
  // Throws InvalidArgumentError naming the known presets on another name.
  static Nav3dOptions Preset(const std::string& name);
  static std::vector<std::string> PresetNames();

  // The generating sigmas (odom3, gps3).
  ObservationModel GeneratingModel() const;
  // An empty string if the options are usable, else what to change.
  std::string Validate() const;
};

// Trajectories "traj-000", ... of SE(3) poses (Trajectory::pose_kind
// kPose3): step 0 holds gps3(0), step t ≥ 1 odom3(t−1, t) and, every
// gps_every-th pose, gps3(t); each factor's noise the generating sigmas.
// Throws InvalidArgumentError with options.Validate()'s message.
Dataset GenerateNav3d(const Nav3dOptions& options);

}  // namespace sigmad
