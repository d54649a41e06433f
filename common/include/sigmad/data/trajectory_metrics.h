// Accuracy of an estimated trajectory against ground truth (DESIGN.md §2).
#pragma once

#include <span>
#include <vector>

#include "sigmad/data/trajectory.h"
#include "sigmad/lie/se2.h"
#include "sigmad/lie/se3.h"

namespace sigmad {

struct TrajectoryErrors {
  double rmse_t = 0.0;       // √(mean ‖t̂ − t_gt‖²), Euclidean
  double rmse_t_axis = 0.0;  // √(mean of dx² and dy² pooled) = rmse_t / √2,
                             // the figure LEO and the paper report (in
                             // SE(3): dx², dy², dz² pooled, rmse_t / √3)
  double rmse_r = 0.0;  // √(mean wrap(φ̂ − φ_gt)²); in SE(3) φ is the
                        // angle of R̂ᵀR_gt, ‖Log(R̂ᵀR_gt)‖
};

// Throws InvalidArgumentError if the lengths differ or are zero.
TrajectoryErrors CompareTrajectories(std::span<const SE2> estimate,
                                     std::span<const SE2> ground_truth);
TrajectoryErrors CompareTrajectories(std::span<const SE3> estimate,
                                     std::span<const SE3> ground_truth);

// The poses of `estimate` of the trajectory's kind (SE(2) or SE(3)), in
// slot order, against its ground truth.
TrajectoryErrors CompareWithGroundTruth(const Trajectory& trajectory,
                                        const Values& estimate);

// The mean of each figure over several trajectories.
class TrajectoryErrorsMean {
 public:
  void Add(const TrajectoryErrors& errors);
  TrajectoryErrors Mean() const;
  int count() const { return count_; }

 private:
  TrajectoryErrors sum_;
  int count_ = 0;
};

// How far mapped landmarks are from their truth (SLAM), pooled over
// trajectories: RMSE = √(Σ ‖p̂ − p‖² / n) over every landmark with a truth
// that a factor saw.
struct LandmarkErrors {
  double sum_squared = 0.0;
  int count = 0;

  // NaN when no landmark was compared.
  double Rmse() const;
  void Add(const LandmarkErrors& other) {
    sum_squared += other.sum_squared;
    count += other.count;
  }
};

// `estimate` in trajectory.landmarks() order (ReplayResult::landmarks);
// NaN entries (never seen) and landmarks without a truth are skipped.
LandmarkErrors CompareLandmarks(const Trajectory& trajectory,
                                std::span<const Vector2> estimate);

}  // namespace sigmad
