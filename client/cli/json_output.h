// JSON forms of the CLI's results, one place for the field names.
#pragma once

#include <nlohmann/json.hpp>

#include "sigmad/data/trajectory_metrics.h"
#include "sigmad/learn/trainer.h"

namespace sigmad::cli {

// {"rmse_t", "rmse_t_axis", "rmse_r"}
nlohmann::json ErrorsToJson(const TrajectoryErrors& errors);
// One training iteration.
nlohmann::json IterationToJson(const IterationRecord& record,
                               const ModelParameters& parameters);

}  // namespace sigmad::cli
