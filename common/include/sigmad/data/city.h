// The city generator: Manhattan-world pose graphs with loop closures on
// revisits, like Olson's M3500 and W10000 graphs (Olson et al., "Fast
// iterative optimization of pose graphs with poor initial estimates", ICRA
// 2006), preset "city".
//
// Ground truth. The streets of a `blocks` × `blocks` grid of city blocks run
// along x = i·L and y = j·L (i, j = 0 … blocks, L = block_length), so the
// city is the square [0, blocks·L]². The robot starts at a random
// intersection and drives 1 m per step; every pose lies on a street at whole
// metres, with a heading that is a multiple of π/2: the direction of its next
// step. A step is the nav2d motion with a quantised turn,
//   xₜ₊₁ = xₜ ∘ SE2(1, 0, ωₜ),  ωₜ ∈ {0, +π/2, −π/2},
// and ωₜ ≠ 0 only when xₜ₊₁ is an intersection: the robot turns as it
// arrives there (the turn is the odometry of the step that reaches it), so
// the pose at an intersection already faces the street it leaves by. The
// choice (straight, left or right) is uniform among the streets that stay
// inside the grid; the way back is never taken (a U-turn, ω = π, would
// be used at a dead end, but a full grid has none).
//
// Measurements, per step in arrival order: step 0 holds a prior on the true
// pose 0 (sigmas kCityPriorSigma); step t ≥ 1 holds
//   odom(t−1, t),  z = (xₜ₋₁⁻¹ ∘ xₜ) ∘ Exp(n), n ~ N(0, diag σ²_odom),
// then, when the robot stands where it stood at least kCityMinLoopGap steps
// before (same position within kCityLoopRadius, any heading) and a uniform
// draw is below loop_probability, one loop closure to the most recent such
// pose j,
//   between(j, t), z = (xⱼ⁻¹ ∘ xₜ) ∘ Exp(n), n ~ N(0, diag σ²_loop).
// Revisits are found in O(1) through a hash of the positions visited.
//
// Deterministic from the seed: trajectory k's path comes from
// Rng::ForStream(seed, k, 0), its measurement noise from (seed, k, 1) and its
// loop decisions from (seed, k, 2). Every revisit draws its loop noise and
// its decision whether it is kept or not, so the odometry does not depend on
// loop_probability and the loop closures of a lower probability are a subset
// (same measurements) of those of a higher one; the data of N steps is the
// first N steps of the data of more.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "sigmad/data/dataset.h"

namespace sigmad {

// Length of every step, in metres.
inline constexpr double kCityStepLength = 1.0;
// Sigma of each component of the prior on pose 0.
inline constexpr double kCityPriorSigma = 1e-3;
// A revisit is a pose within this distance of an earlier one ...
inline constexpr double kCityLoopRadius = 0.5;
// ... visited at least this many steps before.
inline constexpr int kCityMinLoopGap = 20;
// Bound of the city's side blocks · block_length, in metres.
inline constexpr double kCityMaxSide = 1e6;

struct CityOptions {
  int trajectories = 1;
  int steps = 1000;  // poses per trajectory
  std::uint64_t seed = 0;
  int blocks = 10;  // the grid is blocks x blocks city blocks
  // Metres between intersections: a whole number, the steps per block.
  double block_length = 10.0;
  Eigen::Vector3d odom_sigmas{0.05, 0.05, 0.01};
  Eigen::Vector3d loop_sigmas{0.05, 0.05, 0.01};
  double loop_probability = 0.5;  // chance a revisit yields a loop closure

  // An empty string if the options are usable, else what to change.
  std::string Validate() const;
};

// Trajectories "city-000", "city-001", ... as described above; preset
// "city", generating_model the odom and between sigmas. Throws
// InvalidArgumentError with options.Validate()'s message.
Dataset GenerateCity(const CityOptions& options);

}  // namespace sigmad
