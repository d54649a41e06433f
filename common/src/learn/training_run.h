// One Trainer::Train call: the state its optimizers share (θ, the problem,
// the summary being filled, the smoothers), and one method per optimizer,
// each returning the summary through Finish.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <span>
#include <string>

#include "sigmad/learn/trainer.h"

namespace sigmad::learn_internal {

class TrainingRun {
 public:
  TrainingRun(const TrainerOptions& options, ThreadPool& pool,
              TrajectoryExchange& exchange, std::span<const Trajectory> train,
              const ObservationModel& initial, const ProgressCallback& progress,
              const std::atomic<bool>* cancel);

  // The closed-form maximum-likelihood θ, no iteration (kMle).
  TrainerSummary Mle();
  // θ = `model`'s entries, no iteration (kOracle).
  TrainerSummary Given(const ObservationModel& model);
  // LEO: Adam on the sigmas' precisions, its learning rate decaying.
  TrainerSummary Leo();
  // Gradient descent or Adam on θ with the gradient method's gradients.
  TrainerSummary FirstOrder(const GradientOptions& gradient);
  // Levenberg-Marquardt on 0.5‖R‖² + regularization.
  TrainerSummary LevenbergMarquardt(GradientOptions gradient);

 private:
  using Clock = std::chrono::steady_clock;

  // The learned and rescaled models, the timings; the summary to return.
  TrainerSummary Finish(const std::string& termination);
  // Records an iteration started at θ = `at`; false when training must
  // stop (the progress callback said so).
  bool Record(double loss, const TrajectoryErrors& errors,
              Clock::time_point iteration_start, const Eigen::VectorXd& at);
  bool Cancelled() const;
  // Entry k is optimized as log θₖ (kLogSigma and a positive entry).
  bool InLog(int k) const;
  // θ from a step in the optimizer's coordinates, clamped at min_sigma.
  void ApplyStep(const Eigen::VectorXd& step);
  // d/d(optimizer coordinate) = d/dθ ⊙ (θ for log θ, 1 for θ).
  Eigen::VectorXd Chain() const;
  // Whether scaling every sigma alike leaves the loss unchanged (no
  // regularization, every factor's sigmas learned, no kernel).
  bool ScaleInvariant() const;
  // One LM iteration's damped, trust-limited steps from θ until one
  // lowers `loss` (θ moves there) or the damping passes 1e8 (θ stays);
  // returns the loss reached, `loss` itself when none was accepted.
  double DampedStep(const GradientResult& g, bool scale_invariant,
                    const Eigen::VectorXd& trust, int polish_iterations,
                    double* mu, bool* accepted);

  const TrainerOptions& options_;
  ThreadPool& pool_;
  std::span<const Trajectory> train_;
  const ObservationModel& initial_;
  const ProgressCallback& progress_;
  const std::atomic<bool>* cancel_;
  const Clock::time_point start_;
  const ModelParameters parameters_;
  LearningProblem problem_;
  TrainerSummary summary_;
  Eigen::VectorXd theta_;
  LearningWorkspace workspace_;
};

}  // namespace sigmad::learn_internal
