// Before learning starts: that every feature a model, or a θ entry that is
// a feature's weight, reads is carried by the factors it applies to, so
// that a request naming a feature the sessions lack is refused at once
// (-32602 naming the field) rather than failing a job midway.
#pragma once

#include <span>
#include <string>

#include "sigmad/data/trajectory.h"
#include "sigmad/graph/observation_model.h"
#include "sigmad/learn/model_parameters.h"

namespace sigmad::server {

// Throws InvalidArgumentError("<model_path>: <what>") if applying `model`
// to a factor of `runs` reads a feature the factor lacks (or log_dt a
// dt ≤ 0), and "<learn_path>: <entry>: <what>" if a weight entry of
// `parameters` does; <what> names the factor and its session.
void CheckFeaturesCarried(std::span<const Trajectory> runs,
                          const ObservationModel& model,
                          const ModelParameters& parameters,
                          const std::string& model_path,
                          const std::string& learn_path);

}  // namespace sigmad::server
