// The tracking loss (Qadri & Kaess, §3.2; DESIGN.md §4): with the stacked
// residuals rʲ(θ) = vec(x̂ʲ(θ) ⊖ xʲ_gt), x̂ ⊖ x_gt = Log(x_gt⁻¹ ∘ x̂),
//   L(θ) = 1/(2|D|) Σⱼ ‖rʲ(θ)‖² + λ‖θ‖²,
// where x̂ʲ(θ) is the incremental smoother's output on trajectory j: the
// smoothed trajectory after its last update (kSmoothed, the paper's), or each
// pose's estimate right after its own update (kOnline, what a robot acts on).
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "sigmad/data/trajectory.h"
#include "sigmad/data/trajectory_metrics.h"
#include "sigmad/learn/model_parameters.h"
#include "sigmad/learn/packed_record.h"
#include "sigmad/learn/trajectory_exchange.h"
#include "sigmad/solve/isam2.h"
#include "sigmad/solve/trajectory_replay.h"
#include "sigmad/util/thread_pool.h"

namespace sigmad {

enum class LossMode { kSmoothed, kOnline };

const char* LossModeName(LossMode mode);

// What the learner optimizes and how the smoother in the loop runs.
struct LearningProblem {
  LearningProblem(std::span<const Trajectory> runs, ModelParameters params)
      : trajectories(runs), parameters(std::move(params)) {}

  std::span<const Trajectory> trajectories;  // each with ground truth
  ModelParameters parameters;
  LossMode loss = LossMode::kSmoothed;
  double lambda = 0.0;  // weight of λ‖θ‖²
  Isam2Options smoother;
  // Weights of the squared residual components (x, y, θ): the paper's loss
  // has all ones, which lets metres drown radians.
  Eigen::Vector3d residual_weights = Eigen::Vector3d::Ones();
  // The processes sharing the replays (trajectory_exchange.h); null: this
  // process replays every trajectory. Results do not depend on it.
  TrajectoryExchange* exchange = nullptr;

  // Optional anchor: + κ Σₖ (T(θₖ) − T(aₖ))², a Gaussian prior centred at
  // a (e.g. the closed-form mle), T = log for the positive entries (σ,
  // scale, kernel thresholds) and the identity for a bias; empty = none.
  double anchor_weight = 0.0;
  Eigen::VectorXd anchor;

  // Throws InvalidArgumentError naming the first trajectory without ground
  // truth. Factors of types the parameters do not name keep their sigmas.
  void Check() const;
  // The regularization terms λ‖θ‖² + κ‖log θ − log θ_anchor‖²; adds their
  // gradient and Gauss-Newton Hessian (in θ) when asked.
  double Regularization(const Eigen::VectorXd& theta,
                        Eigen::VectorXd* gradient = nullptr,
                        Eigen::MatrixXd* hessian = nullptr) const;
};

// Per-worker smoothers and buffers, so that thousands of replays allocate
// nothing after the first.
class LearningWorkspace {
 public:
  LearningWorkspace(const Isam2Options& options, int workers);
  Isam2& smoother(int worker) { return smoothers_[worker]; }
  ReplayResult& replay(int worker) { return replays_[worker]; }

 private:
  std::vector<Isam2> smoothers_;
  std::vector<ReplayResult> replays_;
};

// One pose's tracking residual: x̂ ⊖ x_gt, or, against a ground truth
// without a trustworthy heading (Trajectory::ground_truth_heading false),
// the position error in the world frame (t̂ − t_gt, 0), which no heading
// enters. J_r_x: its Jacobian with respect to a right perturbation of x̂.
Vector3 PoseTrackingResidual(const SE2& estimate, const SE2& ground_truth,
                             bool heading, Matrix3* J_r_x = nullptr);

// The same for an SE(3) pose: Log(x_gt⁻¹ ∘ x̂) (ρ then φ), or, without a
// trustworthy heading, (t̂ − t_gt, 0, 0, 0).
Vector6 PoseTrackingResidual(const SE3& estimate, const SE3& ground_truth,
                             bool heading, Matrix6* J_r_x = nullptr);

// The weights of an SE(3) pose's six residual components from the (x, y,
// θ) ones: x and y as given, z as y, each rotation component as θ.
Vector6 Se3ResidualWeights(const Eigen::Vector3d& weights);

// vec(√w ⊙ r(x̂ₜ, x_gt,ₜ)), 3 per pose (6 per SE(3) pose, weighted by
// Se3ResidualWeights).
Eigen::VectorXd TrackingResidual(std::span<const SE2> estimate,
                                 std::span<const SE2> ground_truth,
                                 const Eigen::Vector3d& weights,
                                 bool heading = true);
Eigen::VectorXd TrackingResidual(std::span<const SE3> estimate,
                                 std::span<const SE3> ground_truth,
                                 const Eigen::Vector3d& weights,
                                 bool heading = true);

// One trajectory replayed with a model: its residual under the loss mode
// and its accuracy.
struct TrajectoryOutcome {
  Eigen::VectorXd residual;
  TrajectoryErrors smoothed;
  TrajectoryErrors online;
  LandmarkErrors landmarks;  // none without landmarks
};

// Replays trajectory j with θ on `worker`'s smoother; afterwards that
// smoother holds the final state of the replay. `polish` > 0 relinearizes
// the whole graph that many times after the replay (a converged x̂, as the
// implicit-function gradient assumes) and takes the smoothed residual and
// accuracy there.
TrajectoryOutcome ReplayWithModel(const LearningProblem& problem,
                                  const Eigen::VectorXd& theta, std::size_t j,
                                  int worker, LearningWorkspace& workspace,
                                  int polish = 0);

// A TrajectoryOutcome through a TrajectoryExchange, bit for bit.
void WriteOutcome(const TrajectoryOutcome& outcome, RecordWriter& out);
TrajectoryOutcome ReadOutcome(RecordReader& in);

struct LossSummary {
  double loss = 0.0;
  TrajectoryErrors smoothed;  // means over trajectories
  TrajectoryErrors online;
  std::vector<TrajectoryOutcome> outcomes;  // by trajectory
};

// L(θ) and accuracy over all trajectories, in parallel on `pool`, each
// replay polished as ReplayWithModel says.
LossSummary EvaluateLoss(const LearningProblem& problem,
                         const Eigen::VectorXd& theta, ThreadPool& pool,
                         LearningWorkspace& workspace, int polish = 0);

// Accuracy of a model on trajectories (a test set): the smoother replayed on
// each, means of the smoothed and online RMSE. Trajectories need ground
// truth. `exchange` shares the replays over processes (null: none).
struct ModelEvaluation {
  TrajectoryErrors smoothed;
  TrajectoryErrors online;
  int trajectories = 0;
  // The mapped landmarks against their truth, pooled (SLAM; count 0
  // without landmarks).
  LandmarkErrors landmarks;
};
ModelEvaluation EvaluateModel(std::span<const Trajectory> trajectories,
                              const ObservationModel& model,
                              const Isam2Options& smoother, ThreadPool& pool,
                              TrajectoryExchange* exchange = nullptr);

}  // namespace sigmad
