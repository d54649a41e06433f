#include "cli/output/json_output.h"

namespace sigmad::cli {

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
