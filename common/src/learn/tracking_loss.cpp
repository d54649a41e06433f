#include "sigmad/learn/tracking_loss.h"

#include <cmath>

#include "sigmad/error.h"
#include "sigmad/graph/pose_space.h"
#include "sigmad/learn/sharded_for.h"

namespace sigmad {

const char* LossModeName(LossMode mode) {
  return mode == LossMode::kSmoothed ? "smoothed" : "online";
}

void LearningProblem::Check() const {
  if (anchor_weight > 0.0 && anchor.size() != parameters.size()) {
    throw InvalidArgumentError("the anchor needs one value per parameter");
  }
  if (trajectories.empty()) {
    throw InvalidArgumentError("no training trajectories");
  }
  for (const Trajectory& t : trajectories) {
    if (!t.has_ground_truth()) {
      throw InvalidArgumentError("trajectory '" + t.name +
                                 "' has no ground truth to learn from");
    }
  }
}

double LearningProblem::Regularization(const Eigen::VectorXd& theta,
                                       Eigen::VectorXd* gradient,
                                       Eigen::MatrixXd* hessian) const {
  double value = lambda * theta.squaredNorm();
  if (gradient) *gradient += 2.0 * lambda * theta;
  if (hessian) hessian->diagonal().array() += 2.0 * lambda;
  if (anchor_weight > 0.0) {
    for (int k = 0; k < theta.size(); ++k) {
      // d = T(θ) − T(a) and dT/dθ.
      const bool log = parameters.Positive(k);
      const double d =
          log ? std::log(theta[k] / anchor[k]) : theta[k] - anchor[k];
      const double dT = log ? 1.0 / theta[k] : 1.0;
      value += anchor_weight * d * d;
      if (gradient) (*gradient)[k] += 2.0 * anchor_weight * d * dT;
      if (hessian) (*hessian)(k, k) += 2.0 * anchor_weight * dT * dT;
    }
  }
  return value;
}

LearningWorkspace::LearningWorkspace(const Isam2Options& options, int workers)
    : smoothers_(std::max(workers, 1), Isam2(options)),
      replays_(std::max(workers, 1)) {}

Vector3 PoseTrackingResidual(const SE2& estimate, const SE2& ground_truth,
                             bool heading, Matrix3* J_r_x) {
  if (!heading) {
    // t(x̂ ∘ Exp(ξ)) ≈ t̂ + R̂ ρ.
    if (J_r_x) {
      J_r_x->setZero();
      J_r_x->topLeftCorner<2, 2>() = estimate.rotation().Matrix();
    }
    const Vector2 d = estimate.translation() - ground_truth.translation();
    return {d.x(), d.y(), 0.0};
  }
  const Vector3 r = ground_truth.LocalCoordinates(estimate);
  if (J_r_x) *J_r_x = SE2::RightJacobianInverse(r);
  return r;
}

Vector6 PoseTrackingResidual(const SE3& estimate, const SE3& ground_truth,
                             bool heading, Matrix6* J_r_x) {
  if (!heading) {
    // t(x̂ ∘ Exp(ξ)) ≈ t̂ + R̂ ρ.
    if (J_r_x) {
      J_r_x->setZero();
      J_r_x->topLeftCorner<3, 3>() = estimate.rotation().Matrix();
    }
    Vector6 r = Vector6::Zero();
    r.head<3>() = estimate.translation() - ground_truth.translation();
    return r;
  }
  const Vector6 r = ground_truth.LocalCoordinates(estimate);
  if (J_r_x) *J_r_x = SE3::RightJacobianInverse(r);
  return r;
}

Vector6 Se3ResidualWeights(const Eigen::Vector3d& weights) {
  Vector6 w;
  w << weights[0], weights[1], weights[1], weights[2], weights[2], weights[2];
  return w;
}

namespace {

// vec(√w ⊙ r) in either space: w as given for SE(2), Se3ResidualWeights'
// six for SE(3).
template <typename Pose>
Eigen::VectorXd StackedResidual(std::span<const Pose> estimate,
                                std::span<const Pose> ground_truth,
                                const Eigen::Vector3d& weights, bool heading) {
  constexpr int D = KindDim(PoseSpace<Pose>::kKind);
  Eigen::Matrix<double, D, 1> root;
  if constexpr (D == 6) {
    root = Se3ResidualWeights(weights).cwiseSqrt();
  } else {
    root = weights.cwiseSqrt();
  }
  Eigen::VectorXd r(D * static_cast<Eigen::Index>(estimate.size()));
  for (std::size_t t = 0; t < estimate.size(); ++t) {
    r.segment<D>(D * t) = root.cwiseProduct(
        PoseTrackingResidual(estimate[t], ground_truth[t], heading));
  }
  return r;
}

}  // namespace

Eigen::VectorXd TrackingResidual(std::span<const SE2> estimate,
                                 std::span<const SE2> ground_truth,
                                 const Eigen::Vector3d& weights, bool heading) {
  return StackedResidual(estimate, ground_truth, weights, heading);
}

Eigen::VectorXd TrackingResidual(std::span<const SE3> estimate,
                                 std::span<const SE3> ground_truth,
                                 const Eigen::Vector3d& weights, bool heading) {
  return StackedResidual(estimate, ground_truth, weights, heading);
}

namespace {

// A replay's accuracy against the trajectory's ground truth, in its space.
void Accuracy(const Trajectory& t, const ReplayResult& replay,
              TrajectoryOutcome* outcome) {
  if (t.is_se3()) {
    outcome->smoothed = CompareTrajectories(replay.smoothed3, t.ground_truth3);
    outcome->online = CompareTrajectories(replay.online3, t.ground_truth3);
  } else {
    outcome->smoothed = CompareTrajectories(replay.smoothed, t.ground_truth);
    outcome->online = CompareTrajectories(replay.online, t.ground_truth);
  }
  outcome->landmarks = CompareLandmarks(t, replay.landmarks);
}

// The replay's tracking residual under `loss`, in the trajectory's space.
Eigen::VectorXd Residual(const Trajectory& t, const ReplayResult& replay,
                         LossMode loss, const Eigen::Vector3d& weights) {
  const bool smoothed = loss == LossMode::kSmoothed;
  if (t.is_se3()) {
    return TrackingResidual(smoothed ? replay.smoothed3 : replay.online3,
                            t.ground_truth3, weights, t.ground_truth_heading);
  }
  return TrackingResidual(smoothed ? replay.smoothed : replay.online,
                          t.ground_truth, weights, t.ground_truth_heading);
}

}  // namespace

TrajectoryOutcome ReplayWithModel(const LearningProblem& problem,
                                  const Eigen::VectorXd& theta, std::size_t j,
                                  int worker, LearningWorkspace& workspace,
                                  int polish) {
  const Trajectory& t = problem.trajectories[j];
  const ObservationModel model = problem.parameters.ToModel(theta);
  ReplayResult& replay = workspace.replay(worker);
  Isam2& smoother = workspace.smoother(worker);
  ReplayTrajectory(t, &model, &smoother, &replay);
  if (polish > 0) {
    for (int i = 0; i < polish; ++i) smoother.RelinearizeAll();
    if (t.is_se3()) {
      smoother.EstimatePoses(&replay.smoothed3);
    } else {
      smoother.EstimatePoses(&replay.smoothed);
    }
    EstimateLandmarks(t, smoother, &replay.landmarks);
  }
  TrajectoryOutcome outcome;
  Accuracy(t, replay, &outcome);
  outcome.residual =
      Residual(t, replay, problem.loss, problem.residual_weights);
  return outcome;
}

void WriteOutcome(const TrajectoryOutcome& outcome, RecordWriter& out) {
  out.Vector(outcome.residual);
  out.Errors(outcome.smoothed);
  out.Errors(outcome.online);
  out.Scalar(outcome.landmarks.sum_squared);
  out.Scalar(outcome.landmarks.count);
}

TrajectoryOutcome ReadOutcome(RecordReader& in) {
  TrajectoryOutcome outcome;
  outcome.residual = in.Vector();
  outcome.smoothed = in.Errors();
  outcome.online = in.Errors();
  outcome.landmarks.sum_squared = in.Scalar();
  outcome.landmarks.count = static_cast<int>(in.Scalar());
  return outcome;
}

LossSummary EvaluateLoss(const LearningProblem& problem,
                         const Eigen::VectorXd& theta, ThreadPool& pool,
                         LearningWorkspace& workspace, int polish) {
  LossSummary summary;
  const std::size_t n = problem.trajectories.size();
  summary.outcomes.resize(n);
  ShardedFor(problem.exchange, problem.trajectories, pool,
             {.run =
                  [&](std::size_t j, int, int worker) {
                    summary.outcomes[j] = ReplayWithModel(
                        problem, theta, j, worker, workspace, polish);
                  },
              .pack =
                  [&](std::size_t j, RecordWriter& out) {
                    WriteOutcome(summary.outcomes[j], out);
                  },
              .unpack =
                  [&](std::size_t j, RecordReader& in) {
                    summary.outcomes[j] = ReadOutcome(in);
                  }});
  TrajectoryErrorsMean smoothed, online;
  double sum = 0.0;
  for (const TrajectoryOutcome& o : summary.outcomes) {
    sum += o.residual.squaredNorm();
    smoothed.Add(o.smoothed);
    online.Add(o.online);
  }
  summary.loss =
      sum / (2.0 * static_cast<double>(n)) + problem.Regularization(theta);
  summary.smoothed = smoothed.Mean();
  summary.online = online.Mean();
  return summary;
}

ModelEvaluation EvaluateModel(std::span<const Trajectory> trajectories,
                              const ObservationModel& model,
                              const Isam2Options& smoother, ThreadPool& pool,
                              TrajectoryExchange* exchange) {
  LearningWorkspace workspace(smoother, pool.workers());
  std::vector<TrajectoryErrors> smoothed(trajectories.size());
  std::vector<TrajectoryErrors> online(trajectories.size());
  std::vector<LandmarkErrors> landmarks(trajectories.size());
  ShardedTasks tasks;
  tasks.run = [&](std::size_t j, int, int worker) {
    const Trajectory& t = trajectories[j];
    if (!t.has_ground_truth()) {
      throw InvalidArgumentError("trajectory '" + t.name +
                                 "' has no ground truth to evaluate against");
    }
    ReplayResult& replay = workspace.replay(worker);
    ReplayTrajectory(t, &model, &workspace.smoother(worker), &replay);
    TrajectoryOutcome outcome;
    Accuracy(t, replay, &outcome);
    smoothed[j] = outcome.smoothed;
    online[j] = outcome.online;
    landmarks[j] = outcome.landmarks;
  };
  tasks.pack = [&](std::size_t j, RecordWriter& out) {
    out.Errors(smoothed[j]);
    out.Errors(online[j]);
    out.Scalar(landmarks[j].sum_squared);
    out.Scalar(landmarks[j].count);
  };
  tasks.unpack = [&](std::size_t j, RecordReader& in) {
    smoothed[j] = in.Errors();
    online[j] = in.Errors();
    landmarks[j].sum_squared = in.Scalar();
    landmarks[j].count = static_cast<int>(in.Scalar());
  };
  ShardedFor(exchange, trajectories, pool, tasks);
  TrajectoryErrorsMean s, o;
  LandmarkErrors mapped;
  for (std::size_t j = 0; j < trajectories.size(); ++j) {
    s.Add(smoothed[j]);
    o.Add(online[j]);
    mapped.Add(landmarks[j]);
  }
  return {s.Mean(), o.Mean(), static_cast<int>(trajectories.size()), mapped};
}

}  // namespace sigmad
