// session.update's result as the service built it as a DOM before it was
// written as text (update_result.h): the reference the text must equal, for
// the tests and the benchmark.
#pragma once

#include <nlohmann/json.hpp>

#include "session_registry.h"
#include "sigmad/proto/factor_json.h"

namespace sigmad::server::test_util {

inline nlohmann::json UpdateResultDom(const UpdateOutcome& outcome, double us) {
  nlohmann::json estimate = nlohmann::json::array();
  for (const PoseEstimate& p : outcome.estimate) {
    estimate.push_back({{"key", p.key}, {"pose", PoseToJson(p.pose)}});
  }
  return {{"estimate", std::move(estimate)},
          {"poses", outcome.poses},
          {"factors", outcome.factors},
          {"stats",
           {{"updates", outcome.updates},
            {"variables_reeliminated", outcome.variables_reeliminated},
            {"cliques_recomputed", outcome.cliques_recomputed},
            {"variables_relinearized", outcome.variables_relinearized},
            {"update_us", us}}}};
}

}  // namespace sigmad::server::test_util
