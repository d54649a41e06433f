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
//
// Misspecified data: the options gps_correlation, odom_scale_bias,
// odom_heading_drift and gps_outlier_dof add noise the Gaussian model does
// not describe (time-correlated or heavy-tailed gps errors, biased
// odometry), while the factors and generating_model still carry the
// Gaussian sigmas: the closed-form MLE of Σ then fits the wrong model, and
// learning through the smoother can do better. At their defaults (0, off)
// the data is bit for bit that of the generator without them.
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

  // Noise beyond the Gaussian model, all off (0) by default.
  //
  // Time-correlated gps error, ρ in [0, 1): each component of the gps noise
  // is AR(1) along the trajectory, n₀ = σ ε₀, nₜ = ρ nₜ₋₁ + √(1−ρ²) σ εₜ,
  // so every nₜ still has standard deviation σ (lag-k correlation ρᵏ).
  double gps_correlation = 0.0;
  // Odometry translation scale error b, |b| < 0.5: the translation of the
  // true motion is multiplied by (1 + b) before the noise is applied.
  double odom_scale_bias = 0.0;
  // A constant bias d (rad per step) added to the heading change of every
  // odometry measurement, before the noise.
  double odom_heading_drift = 0.0;
  // Heavy-tailed gps noise: 0 for Gaussian, else ν > 2 and every gps noise
  // draw ε (each component, and the innovations of the AR(1) above) is
  // Student-t with ν degrees of freedom scaled to unit variance,
  // ε = t_ν √((ν−2)/ν), so the noise still has standard deviation σ.
  // t_ν = N / √(χ²_ν / ν), with χ²_ν = 2 Gamma(ν/2) from Marsaglia and
  // Tsang's sampler (any real ν, not only integers; one normal and one
  // uniform per try, over 95% of tries accepted): a t draw takes more
  // numbers from the noise stream than a normal one, so the data after it
  // differs from ν = 0's.
  double gps_outlier_dof = 0.0;

  // Heteroscedastic noise from a known feature model (DESIGN.md §4a), off
  // (0) by default. The generating model then carries the terms and each
  // factor the sigmas evaluated for it:
  //   odometry σ_d = σ_d · exp(w_dist · dist + w_turn · turn), all three
  //   components, with dist and turn those of the measured z itself, as a
  //   model reads them (z = m ∘ Exp(g(z) n) by fixed-point iteration, so
  //   the errors whitened by each factor's σ(z) are exactly the normal
  //   draws; a draw with no such z near m, whose noise would feed on
  //   itself, is drawn again: 9 of 5004 draws for h1), and step lengths
  //   drawn from U[1 − spread, 1 + spread] (stream 2 of the trajectory:
  //   spread 0 keeps the paths);
  //   gps σ_d = σ_d · exp(w_q · q), all components, with q ~ U[0, 1] drawn
  //   per measurement (stream 3) and written into the factor as its
  //   carried feature "quality".
  double odom_dist_weight = 0.0;
  double odom_turn_weight = 0.0;
  double step_length_spread = 0.0;  // in [0, 1)
  double gps_quality_weight = 0.0;
  bool Heteroscedastic() const;
  // The preset's (or caller's) sigmas with the feature terms above.
  ObservationModel GeneratingModel() const;

  // The four misspecification fields, as Dataset::misspecification records
  // them.
  Nav2dMisspecification Misspecification() const;

  // An empty string if the options are usable, else what to change.
  std::string Validate() const;

  // The presets (DESIGN.md §5), LEO's two fixed-covariance sets:
  //   "d1": odom (0.1, 0.1, 0.1), gps (1, 1, 0.1)
  //   "d2": odom (1, 2, 0.1),     gps (2, 1, 0.1)
  // and one heteroscedastic set (the feature-model check, DESIGN.md §4a):
  //   "h1": odom σ₀ (0.01, 0.01, 0.004), w_dist 1, w_turn 3, steps of
  //         0.5-1.5 m; gps σ₀ (0.5, 0.5, 0.05), w_quality 1.5
  // Throws InvalidArgumentError naming the known presets on another name.
  static Nav2dOptions Preset(const std::string& name);
  // "d1", "d2".
  static std::vector<std::string> PresetNames();
};

// The checks of Nav2dOptions::Validate() on the misspecification fields:
// an empty string, or what is wrong, naming the field. gps_correlation in
// [0, 1), |odom_scale_bias| < 0.5, odom_heading_drift finite,
// gps_outlier_dof 0 or finite and > 2.
std::string ValidateNav2dMisspecification(const Nav2dMisspecification& m);

// Trajectories "traj-000", "traj-001", ...; step 0 holds gps(0), step t ≥ 1
// holds odom(t−1, t) then gps(t), with
//   odom z = (xₜ₋₁⁻¹ ∘ xₜ) ∘ Exp(n), n ~ N(0, diag σ²_odom),
//   gps  z = xₜ ∘ Exp(n),            n ~ N(0, diag σ²_gps),
// each factor's noise the generating sigmas, which generating_model holds
// too. With the misspecification options, odom z = m ∘ Exp(n) where m is
// xₜ₋₁⁻¹ ∘ xₜ with its translation scaled by (1 + b) and its rotation turned
// by d, and the gps n is AR(1) and/or Student-t as described above;
// dataset.misspecification records them. Throws InvalidArgumentError with
// options.Validate()'s message.
Dataset GenerateNav2d(const Nav2dOptions& options);

}  // namespace sigmad
