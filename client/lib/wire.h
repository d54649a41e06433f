// The JSON forms the client sends (proto-json/PROTOCOL.md "Types"), from the
// engine's types.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sigmad/data/trajectory.h"
#include "sigmad/graph/factor.h"
#include "sigmad/graph/observation_model.h"
#include "sigmad/lie/se2.h"

namespace sigmad::client {

// [x, y, theta]
nlohmann::json PoseToWire(const SE2& pose);
// {"type", "keys", "z", "sigmas"?}; sigmas only when `model` has none for
// the factor's type or they differ from the model's.
nlohmann::json FactorToWire(const Factor& factor,
                            const ObservationModel& model);
// session.update params for step t of a trajectory: pose t (with its ground
// truth when the trajectory has it, no guess) and the step's factors.
nlohmann::json StepUpdateParams(const std::string& session,
                                const Trajectory& trajectory, std::size_t t,
                                const ObservationModel& model);
// A model of all-ones sigmas for the named factor types.
nlohmann::json OnesModel(const std::vector<std::string>& types);
// Comma-separated list, empty items dropped ("a,,b" → {a, b}).
std::vector<std::string> SplitList(const std::string& text);

}  // namespace sigmad::client
