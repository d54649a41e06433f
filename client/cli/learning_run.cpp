#include "cli/learning_run.h"

#include "sigmad/error.h"

namespace sigmad::cli {

LearningRun RunLearning(const TrainerOptions& options, const Dataset& train,
                        const Dataset* test, ThreadPool& pool,
                        const std::optional<Eigen::VectorXd>& initial,
                        const ProgressCallback& progress) {
  const ModelParameters parameters =
      ModelParameters::ForTrajectories(train.trajectories);
  Eigen::VectorXd theta = Eigen::VectorXd::Ones(parameters.size());
  if (initial) {
    if (initial->size() != parameters.size()) {
      std::string names;
      for (int k = 0; k < parameters.size(); ++k) {
        if (k > 0) names.append(",");
        names.append(parameters.Name(k));
      }
      throw InvalidArgumentError("--init needs " +
                                 std::to_string(parameters.size()) +
                                 " sigmas (" + names + ")");
    }
    theta = *initial;
  }
  Trainer trainer(options, pool);
  LearningRun run;
  run.summary = trainer.Train(train.trajectories, parameters.ToModel(theta),
                              &train.generating_model, progress);
  run.train = EvaluateModel(train.trajectories, run.summary.learned,
                            options.smoother, pool);
  if (test) {
    run.test = EvaluateModel(test->trajectories, run.summary.learned,
                             options.smoother, pool);
  }
  return run;
}

}  // namespace sigmad::cli
