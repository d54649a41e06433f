// Closed-form baselines that need no smoother.
//   MaximumLikelihoodModel: each measurement model fit on its own to the
//   factor errors evaluated at the ground truth (the surrogate-loss
//   estimator): a bias β = the mean of −e with β = 0 (range, heading); an
//   odometry scale s = Σ z·Δ / Σ |z|² over the measured and true
//   translations (least squares; the measurement's own noise attenuates it
//   by |z|² / (|z|² + σ²)); then σ per component = the RMS of that
//   component with those corrections. A kernel's threshold has no closed
//   form: it keeps the base model's value. Nor, against a ground truth
//   without a heading, has any quantity of a type whose error needs one
//   (all but gps_xy and range; a scale is then fit on distances): those
//   keep theirs too, and `kept` gets their names.
//   Feature models (DESIGN.md §4a) have no closed form: the weights of a
//   sigma's model and its σ₀ maximize the Gaussian likelihood of the
//   errors, Σᵢ −log σᵢ − eᵢ²/(2σᵢ²) with log σᵢ = log σ₀ + Σ wⱼ fⱼ(zᵢ), by
//   Newton's method with the Fisher information (scoring) from the plain
//   estimate; a bias's, β(z) = β₀ + Σ wⱼ fⱼ(z), are least squares of the
//   errors (linear, one step). Weights on a scale or a threshold are kept.
//   MaximumLikelihoodScale: the common factor c that maximizes the Gaussian
//   likelihood of the ground-truth errors under the model c·σ,
//   c² = (1/N) Σᵢ Σ_d eᵢd² / σ_d²: the scale the tracking loss cannot see.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "sigmad/data/trajectory.h"
#include "sigmad/learn/model_parameters.h"

namespace sigmad {

ObservationModel MaximumLikelihoodModel(
    std::span<const Trajectory> runs, const ModelParameters& parameters,
    std::vector<std::string>* kept = nullptr);

double MaximumLikelihoodScale(std::span<const Trajectory> runs,
                              const ObservationModel& model,
                              const ModelParameters& parameters);

}  // namespace sigmad
