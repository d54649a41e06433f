#include "cli/json_output.h"

namespace sigmad::cli {

nlohmann::json ErrorsToJson(const TrajectoryErrors& errors, bool heading) {
  return {{"rmse_t", errors.rmse_t},
          {"rmse_t_axis", errors.rmse_t_axis},
          {"rmse_r", heading ? nlohmann::json(errors.rmse_r) : nullptr}};
}

bool HeadingsKnown(std::span<const Trajectory> runs) {
  for (const Trajectory& t : runs) {
    if (!t.ground_truth_heading) return false;
  }
  return true;
}

nlohmann::json IterationToJson(const IterationRecord& record,
                               const ModelParameters& parameters) {
  nlohmann::json theta = nlohmann::json::object();
  for (int k = 0; k < parameters.size(); ++k) {
    theta[parameters.Name(k)] = record.theta[k];
  }
  return {{"iteration", record.iteration},
          {"loss", record.loss},
          {"train", ErrorsToJson(record.train)},
          {"theta", theta},
          {"elapsed_s", record.elapsed_s},
          {"iteration_s", record.iteration_s}};
}

}  // namespace sigmad::cli
