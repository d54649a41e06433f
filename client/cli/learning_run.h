// One learning run as the CLI does it: train on a dataset, evaluate the
// learned model on the training and test sets. Shared by `learn` and
// `reproduce`.
#pragma once

#include <functional>
#include <optional>

#include "sigmad/data/dataset.h"
#include "sigmad/learn/trainer.h"

namespace sigmad::cli {

struct LearningRun {
  TrainerSummary summary;
  ModelEvaluation train;
  std::optional<ModelEvaluation> test;
};

// `initial` defaults to every sigma 1 (LEO's start).
LearningRun RunLearning(const TrainerOptions& options, const Dataset& train,
                        const Dataset* test, ThreadPool& pool,
                        const std::optional<Eigen::VectorXd>& initial,
                        const ProgressCallback& progress = {});

}  // namespace sigmad::cli
