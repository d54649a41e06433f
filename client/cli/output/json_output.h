// JSON forms of the CLI's results, one place for the field names.
#pragma once

#include <nlohmann/json.hpp>
#include <span>

#include "sigmad/data/trajectory_metrics.h"
#include "sigmad/learn/trainer.h"
#include "sigmad/proto/messages.h"

namespace sigmad::cli {

// The errors' JSON form is proto-json's ErrorsToJson (sigmad/proto/messages.h).
// One training iteration.
nlohmann::json IterationToJson(const IterationRecord& record,
                               const ModelParameters& parameters);

}  // namespace sigmad::cli
