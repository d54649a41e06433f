#include "cli/files/learning_run.h"

#include "sigmad/error.h"

namespace sigmad::cli {

ObservationModel StartingModel(const Dataset& train,
                               const std::optional<Eigen::VectorXd>& initial,
                               const ObservationModel* init_model) {
  const ModelParameters sigmas =
      ModelParameters::ForTrajectories(train.trajectories);
  ObservationModel start =
      init_model ? *init_model
                 : sigmas.ToModel(Eigen::VectorXd::Ones(sigmas.size()));
  if (!initial) return start;
  if (initial->size() != sigmas.size()) {
    std::string names;
    for (int k = 0; k < sigmas.size(); ++k) {
      if (k > 0) names.append(",");
      names.append(sigmas.Name(k));
    }
    throw InvalidArgumentError("--init needs " + std::to_string(sigmas.size()) +
                               " sigmas (" + names + ")");
  }
  return sigmas.Sigmas(start).ToModel(*initial);
}

LearningRun RunLearning(const TrainerOptions& options, const Dataset& train,
                        const Dataset* test, ThreadPool& pool,
                        const ObservationModel& start,
                        const ProgressCallback& progress,
                        TrajectoryExchange* exchange) {
  LocalExchange local;
  TrajectoryExchange& processes = exchange ? *exchange : local;
  Trainer trainer(options, pool, processes);
  LearningRun run;
  run.summary = trainer.Train(train.trajectories, start,
                              &train.generating_model, progress);
  run.train = EvaluateModel(train.trajectories, run.summary.learned,
                            options.smoother, pool, &processes);
  if (test) {
    run.test = EvaluateModel(test->trajectories, run.summary.learned,
                             options.smoother, pool, &processes);
  }
  return run;
}

}  // namespace sigmad::cli
