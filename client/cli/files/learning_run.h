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

// The model training starts from: `init_model` (a model file's: it also
// gives the biases, scales and kernels to keep or learn), else every sigma
// 1 (LEO's start); `initial`, if given, then sets the sigmas of the types
// in the training set, in ModelParameters::ForTrajectories order. Throws
// InvalidArgumentError naming the sigmas when `initial` has the wrong size.
ObservationModel StartingModel(const Dataset& train,
                               const std::optional<Eigen::VectorXd>& initial,
                               const ObservationModel* init_model);

// `exchange`: the processes sharing the trajectories (null: this one).
LearningRun RunLearning(const TrainerOptions& options, const Dataset& train,
                        const Dataset* test, ThreadPool& pool,
                        const ObservationModel& start,
                        const ProgressCallback& progress = {},
                        TrajectoryExchange* exchange = nullptr);

}  // namespace sigmad::cli
