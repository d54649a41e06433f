// A session as one store record: its session.create params (with the model
// it has now) and one session.update holding its whole stream, each pose
// with the guess its update used and each factor with its own sigmas only
// where it came with them. Fed back through the service's create and update
// path it rebuilds the same smoother: the same updates in the same order
// (poses are written as [x, y, θ], so angles agree to the last bit or two).
#pragma once

#include <nlohmann/json.hpp>

#include "session_registry.h"

namespace sigmad::server {

// {"op": "snapshot", "id", "create": {...}, "update": {...}}. On the
// session's executor.
nlohmann::json SessionSnapshot(const Session& session,
                               const nlohmann::json& create_params);

}  // namespace sigmad::server
