// What `sigmactl reproduce --mrclam` learns, and from where: the plain
// model (the hand settings' five sigmas, Gaussian) and the feature model
// (odometry noise per second and of speed, a range sigma growing with the
// range, a bias per component with a per-robot bearing offset, a Huber
// kernel on the readings).
#pragma once

#include "cli/reproduce/reproduce_rows.h"

namespace sigmad::cli {

// The odometry rate the hand settings are meant for (10 Hz): the feature
// model's per-second sigmas start at theirs over √kMrclamHandDt.
inline constexpr double kMrclamHandDt = 0.1;

// odom.sigma and bearing_range.sigma from the hand settings
// (MrclamDatasetOptions::HandModel).
RowRecipe MrclamPlainRecipe(LossMode loss = LossMode::kSmoothed);

// The feature model, from the hand settings:
//   odometry σ(z) = σ₁ · dt^0.5 · exp(w_v · v)  per component (σ₁ per
//     second; the exponent of dt held: a random walk in time),
//   bearing σ constant; range σ(z) = σ₀ · exp(w_r · range),
//   bias β_bearing = β₀ + b₂ · robot:2 + b₃ · robot:3 (robot 1 the
//     reference: robots 4 and 5, never trained on, get β₀), β_range = β₀,
//   a Huber kernel on the bearing-range readings (c learned, from 3).
RowRecipe MrclamFeatureRecipe(LossMode loss = LossMode::kSmoothed);

}  // namespace sigmad::cli
