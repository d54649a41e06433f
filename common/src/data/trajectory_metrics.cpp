#include "sigmad/data/trajectory_metrics.h"

#include <cmath>
#include <limits>
#include <string>

#include "sigmad/error.h"
#include "sigmad/graph/pose_space.h"

namespace sigmad {

namespace {

void CheckLengths(std::size_t estimate, std::size_t ground_truth) {
  if (estimate != ground_truth || estimate == 0) {
    throw InvalidArgumentError(
        "cannot compare a trajectory of " + std::to_string(estimate) +
        " poses with a ground truth of " + std::to_string(ground_truth));
  }
}

// The squared angle between two rotations.
double SquaredAngle(const SO2& a, const SO2& b) {
  const double dphi = a.Between(b).Log();
  return dphi * dphi;
}
double SquaredAngle(const SO3& a, const SO3& b) {
  return a.Between(b).Log().squaredNorm();
}

// The figures in either space: translation pooled over its axes.
template <typename Pose>
TrajectoryErrors Compare(std::span<const Pose> estimate,
                         std::span<const Pose> ground_truth) {
  CheckLengths(estimate.size(), ground_truth.size());
  constexpr double kAxes =
      PoseSpace<Pose>::kKind == VariableKind::kPose3 ? 3 : 2;
  double sum_t = 0.0;
  double sum_r = 0.0;
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    sum_t += (estimate[i].translation() - ground_truth[i].translation())
                 .squaredNorm();
    sum_r += SquaredAngle(estimate[i].rotation(), ground_truth[i].rotation());
  }
  const double n = static_cast<double>(estimate.size());
  TrajectoryErrors errors;
  errors.rmse_t = std::sqrt(sum_t / n);
  errors.rmse_t_axis = std::sqrt(sum_t / (kAxes * n));
  errors.rmse_r = std::sqrt(sum_r / n);
  return errors;
}

}  // namespace

TrajectoryErrors CompareTrajectories(std::span<const SE3> estimate,
                                     std::span<const SE3> ground_truth) {
  return Compare(estimate, ground_truth);
}

TrajectoryErrors CompareTrajectories(std::span<const SE2> estimate,
                                     std::span<const SE2> ground_truth) {
  return Compare(estimate, ground_truth);
}

TrajectoryErrors CompareWithGroundTruth(const Trajectory& trajectory,
                                        const Values& estimate) {
  if (!trajectory.is_se3()) {
    return CompareTrajectories(estimate.poses(), trajectory.ground_truth);
  }
  std::vector<SE3> poses;
  for (std::size_t s = 0; s < estimate.size(); ++s) {
    if (estimate.kind(s) == VariableKind::kPose3) {
      poses.push_back(estimate.pose3_at_slot(s));
    }
  }
  return CompareTrajectories(poses, trajectory.ground_truth3);
}

void TrajectoryErrorsMean::Add(const TrajectoryErrors& errors) {
  sum_.rmse_t += errors.rmse_t;
  sum_.rmse_t_axis += errors.rmse_t_axis;
  sum_.rmse_r += errors.rmse_r;
  ++count_;
}

TrajectoryErrors TrajectoryErrorsMean::Mean() const {
  if (count_ == 0) return {};
  const double n = count_;
  return {sum_.rmse_t / n, sum_.rmse_t_axis / n, sum_.rmse_r / n};
}

double LandmarkErrors::Rmse() const {
  return count == 0 ? std::numeric_limits<double>::quiet_NaN()
                    : std::sqrt(sum_squared / count);
}

LandmarkErrors CompareLandmarks(const Trajectory& trajectory,
                                std::span<const Vector2> estimate) {
  const std::vector<TrajectoryLandmark>& landmarks = trajectory.landmarks();
  if (estimate.size() != landmarks.size()) {
    throw InvalidArgumentError("cannot compare " +
                               std::to_string(estimate.size()) +
                               " landmark estimates with " +
                               std::to_string(landmarks.size()) + " landmarks");
  }
  LandmarkErrors errors;
  for (std::size_t i = 0; i < landmarks.size(); ++i) {
    if (!landmarks[i].truth || !estimate[i].allFinite()) continue;
    errors.sum_squared += (estimate[i] - *landmarks[i].truth).squaredNorm();
    ++errors.count;
  }
  return errors;
}

}  // namespace sigmad
