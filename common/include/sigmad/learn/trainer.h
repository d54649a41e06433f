// The outer loop: learning θ by descending the tracking loss through the
// smoother (or LEO's energy loss), with a record per iteration, cooperative
// cancellation and a progress callback.
//
// Optimizers: gradient descent (the paper), Adam, and Levenberg-Marquardt on
// the outer least-squares problem (the tracking loss is 0.5‖R(θ)‖² and fd or
// ift give its Jacobian S, so the damped Gauss-Newton step
// −(SᵀS + μ diag SᵀS)⁻¹ Sᵀr costs no extra replays). Positivity by clamping
// θ ≥ min_sigma or by optimizing φ = log σ.
//
// Scale: the smoothed estimate is invariant to scaling every σ by one factor
// (without robust kernels, whose thresholds are in whitened units), so the
// tracking loss fixes ratios only. Without regularization and with every
// factor's sigmas learned, LM keeps the product of the sigmas fixed (its
// step is projected off that flat direction); the summary reports the
// learned sigmas and their maximum-likelihood rescale (sigmas only).
//
// θ may hold biases, scales and kernel thresholds too (ModelParameters):
// the positive entries are optimized as logs (or clamped), a bias as it is.
// LEO learns the precisions of the sigmas and holds the rest at their
// initial values (its energy loss is defined on precisions).
//
// Small training sets: the tracking loss is flat in some directions of θ,
// and its minimum over 5 × 100 steps overfits (measured: +7% test RMSE_t on
// d1). anchor_weight adds a Gaussian prior κ‖log σ − log σ_mle‖² centred at
// the closed-form estimate, which the tracking loss then corrects where the
// data inform it.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "sigmad/learn/gradient.h"
#include "sigmad/learn/leo.h"
#include "sigmad/learn/trajectory_exchange.h"

namespace sigmad {

enum class LearnMethod { kFd, kFdCentral, kIft, kLeo, kMle, kOracle };
enum class Optimizer { kGradientDescent, kAdam, kLevenbergMarquardt };
enum class Positivity { kLogSigma, kClamp };

const char* LearnMethodName(LearnMethod method);
std::optional<LearnMethod> ParseLearnMethod(const std::string& name);
const char* OptimizerName(Optimizer optimizer);
std::optional<Optimizer> ParseOptimizer(const std::string& name);

struct TrainerOptions {
  LearnMethod method = LearnMethod::kFd;
  // Levenberg-Marquardt for fd / ift; LEO always uses its own Adam.
  Optimizer optimizer = Optimizer::kLevenbergMarquardt;
  Positivity positivity = Positivity::kLogSigma;
  int iterations = 100;
  // Stop when an accepted step lowers the loss by less than this fraction
  // (LM), or the step's largest component falls below step_tolerance.
  double tolerance = 1e-10;
  double step_tolerance = 1e-9;
  // Gradient descent and Adam step size (on log σ with kLogSigma).
  double learning_rate = 0.05;
  double lm_initial_damping = 1e-3;
  double min_sigma = 1e-4;
  LossMode loss = LossMode::kSmoothed;
  double lambda = 0.0;
  Eigen::Vector3d residual_weights = Eigen::Vector3d::Ones();
  // κ of a prior κ‖log σ − log σ_mle‖² centred at the closed-form estimate;
  // 0 = none (the paper's loss).
  double anchor_weight = 0.0;
  GradientOptions gradient;  // method is set from `method`
  // LEO's published settings.
  LeoOptions leo;
  double leo_learning_rate = 0.1;
  double leo_decay = 0.95;
  Isam2Options smoother;
  // What θ is (ModelParameters' names: "odom.sigma", "range.bias",
  // "odom.scale", "range.huber", ...); empty: every sigma of the types in
  // the training set, plus each bias and scale the initial model declares.
  // Quantities not learned keep the initial model's values.
  std::vector<std::string> learn;

  std::string Validate() const;
};

struct IterationRecord {
  int iteration = 0;
  double loss = 0.0;
  TrajectoryErrors train;  // smoothed accuracy at θ of this iteration
  Eigen::VectorXd theta;   // in the order of TrainerSummary::parameters
  double elapsed_s = 0.0;  // since Train started
  double iteration_s = 0.0;
};

struct TrainerSummary {
  LearnMethod method = LearnMethod::kFd;
  // What θ was: its entries' names and kinds.
  ModelParameters parameters{std::vector<FactorType>{FactorType::kOdom}};
  ObservationModel learned;   // as learned
  ObservationModel rescaled;  // times the maximum-likelihood common factor
  double scale = 1.0;         // that factor
  std::vector<IterationRecord> history;
  int iterations = 0;
  bool cancelled = false;
  std::string termination;
  double median_iteration_s = 0.0;
  double total_s = 0.0;
};

// Return false to stop training after this iteration.
using ProgressCallback = std::function<bool(const IterationRecord&)>;

class Trainer {
 public:
  // Throws InvalidArgumentError if !options.Validate().empty(). Replays
  // every trajectory in this process.
  Trainer(const TrainerOptions& options, ThreadPool& pool);
  // Shares the replays with the other processes of `exchange` (each calls
  // Train with the same arguments, and each gets the same summary, bit for
  // bit the one process's).
  Trainer(const TrainerOptions& options, ThreadPool& pool,
          TrajectoryExchange& exchange);
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;

  // Learns from `train` (ground truth needed) starting at `initial`;
  // `oracle` is what kOracle returns (the generating model). Checks
  // `cancel` between iterations. kMle and kOracle run no iteration.
  TrainerSummary Train(std::span<const Trajectory> train,
                       const ObservationModel& initial,
                       const ObservationModel* oracle = nullptr,
                       const ProgressCallback& progress = {},
                       const std::atomic<bool>* cancel = nullptr);

 private:
  TrainerOptions options_;
  ThreadPool& pool_;
  LocalExchange local_;
  TrajectoryExchange& exchange_;
};

}  // namespace sigmad
