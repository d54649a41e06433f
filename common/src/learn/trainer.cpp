#include "sigmad/learn/trainer.h"

#include "sigmad/error.h"
#include "training_run.h"

namespace sigmad {

const char* LearnMethodName(LearnMethod method) {
  switch (method) {
    case LearnMethod::kFd:
      return "fd";
    case LearnMethod::kFdCentral:
      return "fd-central";
    case LearnMethod::kIft:
      return "ift";
    case LearnMethod::kLeo:
      return "leo";
    case LearnMethod::kMle:
      return "mle";
    case LearnMethod::kOracle:
      return "oracle";
  }
  return "unknown";
}

std::optional<LearnMethod> ParseLearnMethod(const std::string& name) {
  for (LearnMethod m :
       {LearnMethod::kFd, LearnMethod::kFdCentral, LearnMethod::kIft,
        LearnMethod::kLeo, LearnMethod::kMle, LearnMethod::kOracle}) {
    if (name == LearnMethodName(m)) return m;
  }
  return std::nullopt;
}

const char* OptimizerName(Optimizer optimizer) {
  switch (optimizer) {
    case Optimizer::kGradientDescent:
      return "gd";
    case Optimizer::kAdam:
      return "adam";
    case Optimizer::kLevenbergMarquardt:
      return "lm";
  }
  return "unknown";
}

std::optional<Optimizer> ParseOptimizer(const std::string& name) {
  for (Optimizer o : {Optimizer::kGradientDescent, Optimizer::kAdam,
                      Optimizer::kLevenbergMarquardt}) {
    if (name == OptimizerName(o)) return o;
  }
  return std::nullopt;
}

std::string TrainerOptions::Validate() const {
  if (iterations < 0) return "iterations must be >= 0";
  if (!(learning_rate > 0.0)) return "learning rate must be > 0";
  if (!(lambda >= 0.0)) return "lambda must be >= 0";
  if (!(min_sigma > 0.0)) return "min_sigma must be > 0";
  if (!(lm_initial_damping > 0.0)) return "lm_initial_damping must be > 0";
  if (leo.samples < 1) return "leo samples must be >= 1";
  if (std::string g = gradient.Validate(); !g.empty()) return g;
  return smoother.Validate();
}

Trainer::Trainer(const TrainerOptions& options, ThreadPool& pool)
    : Trainer(options, pool, local_) {}

Trainer::Trainer(const TrainerOptions& options, ThreadPool& pool,
                 TrajectoryExchange& exchange)
    : options_(options), pool_(pool), exchange_(exchange) {
  if (std::string problem = options.Validate(); !problem.empty()) {
    throw InvalidArgumentError("trainer options: " + problem);
  }
}

TrainerSummary Trainer::Train(std::span<const Trajectory> train,
                              const ObservationModel& initial,
                              const ObservationModel* oracle,
                              const ProgressCallback& progress,
                              const std::atomic<bool>* cancel) {
  learn_internal::TrainingRun run(options_, pool_, exchange_, train, initial,
                                  progress, cancel);
  switch (options_.method) {
    case LearnMethod::kMle:
      return run.Mle();
    case LearnMethod::kOracle:
      if (!oracle) throw InvalidArgumentError("oracle needs the true model");
      return run.Given(*oracle);
    case LearnMethod::kLeo:
      return run.Leo();
    default:
      break;
  }
  GradientOptions gradient = options_.gradient;
  gradient.method = options_.method == LearnMethod::kIft ? GradientMethod::kIft
                    : options_.method == LearnMethod::kFdCentral
                        ? GradientMethod::kFdCentral
                        : GradientMethod::kFd;
  if (options_.optimizer != Optimizer::kLevenbergMarquardt) {
    return run.FirstOrder(gradient);
  }
  return run.LevenbergMarquardt(gradient);
}

}  // namespace sigmad
