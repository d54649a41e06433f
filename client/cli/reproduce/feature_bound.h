// How well any estimator can recover a feature model's φ from a training
// set: the Cramér-Rao bound. For a sigma whose log is linear in the
// features, log σᵢ = xᵢᵀβ with xᵢ = (1, f₁(zᵢ), ...), and Gaussian errors
// eᵢ ~ N(0, σᵢ²) at the ground truth, the Fisher information of β is
// 2 Σᵢ xᵢxᵢᵀ, the same for each component of the factor type; an unbiased
// estimator's covariance is at least its inverse, and the MLE attains it as
// the sample grows. Issue 12 asks every coefficient within 10 % on 5 × 100
// training steps: this says how likely that is for an estimator as good as
// any can be.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "sigmad/data/dataset.h"
#include "sigmad/graph/observation_model.h"

namespace sigmad::cli {

struct FeatureBoundSummary {
  // By φ entry name ("odom.x", "odom.x@dist", ...): the bound's standard
  // deviation, relative (σ₀: of log σ₀; a weight: over |w|).
  std::map<std::string, double> relative_std;
  // For an efficient estimator (φ̂ ~ N(φ, bound)), drawn `draws` times: the
  // chance that every coefficient is within `tolerance` (relative), and the
  // median of the largest relative error.
  double p_all_within = 0.0;
  double median_largest_error = 0.0;
};

// `features` by factor type name ("odom": {"dist", "turn"}); `truth` the
// generating model (its φ the point the bound is taken at).
FeatureBoundSummary FeatureModelBound(
    const Dataset& train, const ObservationModel& truth,
    const std::map<std::string, std::vector<std::string>>& features,
    double tolerance, int draws, std::uint64_t seed);

}  // namespace sigmad::cli
