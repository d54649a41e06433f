// JSON forms of the CLI's results, one place for the field names.
#pragma once

#include <nlohmann/json.hpp>
#include <span>

#include "sigmad/data/trajectory_metrics.h"
#include "sigmad/learn/trainer.h"

namespace sigmad::cli {

// {"rmse_t", "rmse_t_axis", "rmse_r"}; against a ground truth without a
// heading (Trajectory::ground_truth_heading false) "rmse_r" is null, since
// nothing measured it.
nlohmann::json ErrorsToJson(const TrajectoryErrors& errors,
                            bool heading = true);
// Whether every trajectory's ground truth has a heading.
bool HeadingsKnown(std::span<const Trajectory> runs);
// One training iteration.
nlohmann::json IterationToJson(const IterationRecord& record,
                               const ModelParameters& parameters);

}  // namespace sigmad::cli
