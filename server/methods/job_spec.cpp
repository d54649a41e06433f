#include "methods/job_spec.h"

#include <utility>
#include <vector>

#include "sigmad/error.h"
#include "sigmad/proto/dataset_json.h"

namespace sigmad::server {
namespace {

nlohmann::json TrajectoriesToJson(const std::vector<Trajectory>& runs) {
  Dataset dataset;
  dataset.trajectories = runs;
  return DatasetToJson(dataset);
}

}  // namespace

std::shared_ptr<JobSpec> JobSpecFromParams(LearnStartParams p) {
  auto spec = std::make_shared<JobSpec>();
  TrainerOptions& o = spec->options;
  o.method = p.method;
  if (p.optimizer) o.optimizer = *p.optimizer;
  o.iterations = p.iterations;
  if (p.lr) o.learning_rate = *p.lr;
  o.anchor_weight = p.mle_prior;
  o.learn = std::move(p.learn);
  spec->init = std::move(p.init);
  spec->oracle = std::move(p.oracle);
  if (std::string problem = o.Validate(); !problem.empty()) {
    throw InvalidArgumentError("params: " + problem);
  }
  return spec;
}

nlohmann::json StoredJobSpec(const nlohmann::json& params,
                             const JobSpec& spec) {
  return {{"params", params},
          {"train", TrajectoriesToJson(spec.train)},
          {"test", TrajectoriesToJson(spec.test)}};
}

std::shared_ptr<JobSpec> JobSpecFromStored(const nlohmann::json& record,
                                           const std::string& name) {
  std::shared_ptr<JobSpec> spec =
      JobSpecFromParams(ParseLearnStartParams(record.at("params")));
  spec->train =
      DatasetFromJson(record.at("train"), name + ".train").trajectories;
  spec->test = DatasetFromJson(record.at("test"), name + ".test").trajectories;
  return spec;
}

}  // namespace sigmad::server
