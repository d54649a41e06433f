// Closed-form baselines that need no smoother.
//   MaximumLikelihoodSigmas: σ per type and component = the RMS of that
//   component of the factor errors evaluated at the ground truth — the
//   surrogate-loss estimator (each measurement model fit on its own).
//   MaximumLikelihoodScale: the common factor c that maximizes the Gaussian
//   likelihood of the ground-truth errors under the model c·σ,
//   c² = (1/N) Σᵢ Σ_d eᵢd² / σ_d²: the scale the tracking loss cannot see.
#pragma once

#include <span>

#include "sigmad/data/trajectory.h"
#include "sigmad/learn/model_parameters.h"

namespace sigmad {

ObservationModel MaximumLikelihoodSigmas(std::span<const Trajectory> runs,
                                         const ModelParameters& parameters);

double MaximumLikelihoodScale(std::span<const Trajectory> runs,
                              const ObservationModel& model,
                              const ModelParameters& parameters);

}  // namespace sigmad
