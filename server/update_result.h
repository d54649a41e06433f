// session.update's result as JSON text, written straight into a string:
// byte for byte what DumpLine writes of the same result built as a DOM
// (members sorted, nlohmann's number forms; json_text.h), without the DOM.
//   {"estimate": [{"key": k, "pose": [x, y, theta]}], "factors": n,
//    "poses": n, "stats": {"cliques_recomputed", "update_us", "updates",
//    "variables_reeliminated", "variables_relinearized"}}
#pragma once

#include <string>

#include "session_registry.h"

namespace sigmad::server {

std::string UpdateResultText(const UpdateOutcome& outcome, double update_us);

}  // namespace sigmad::server
