#include "sigmad/data/trajectory_metrics.h"

#include <cmath>
#include <string>

#include "sigmad/error.h"

namespace sigmad {

TrajectoryErrors CompareTrajectories(std::span<const SE2> estimate,
                                     std::span<const SE2> ground_truth) {
  if (estimate.size() != ground_truth.size() || estimate.empty()) {
    throw InvalidArgumentError(
        "cannot compare a trajectory of " + std::to_string(estimate.size()) +
        " poses with a ground truth of " + std::to_string(ground_truth.size()));
  }
  double sum_t = 0.0;
  double sum_r = 0.0;
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    sum_t += (estimate[i].translation() - ground_truth[i].translation())
                 .squaredNorm();
    const double dphi =
        estimate[i].rotation().Between(ground_truth[i].rotation()).Log();
    sum_r += dphi * dphi;
  }
  const double n = static_cast<double>(estimate.size());
  TrajectoryErrors errors;
  errors.rmse_t = std::sqrt(sum_t / n);
  errors.rmse_t_axis = std::sqrt(sum_t / (2.0 * n));
  errors.rmse_r = std::sqrt(sum_r / n);
  return errors;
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

}  // namespace sigmad
