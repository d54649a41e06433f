// Replaying a trajectory through the incremental smoother exactly as the robot
// would: step t adds pose t with its guess (the previous estimate composed
// with the odometry of step t) and the factors whose newest key is t, one
// update per step. The inner loop of learning: it reuses the smoother's and
// the result's storage and logs nothing.
#pragma once

#include <vector>

#include "sigmad/data/trajectory.h"
#include "sigmad/graph/observation_model.h"
#include "sigmad/solve/isam2.h"

namespace sigmad {

struct ReplayResult {
  std::vector<SE2> smoothed;     // every pose after the last update
  std::vector<SE2> online;       // pose t right after update t
  std::vector<double> update_s;  // per update, when timing is asked for
};

struct ReplayOptions {
  bool record_online = true;
  bool record_update_times = false;
};

// Resets `smoother` and replays the trajectory; `model` (may be null)
// overrides the noise of the factor types it names.
void ReplayTrajectory(const Trajectory& trajectory,
                      const ObservationModel* model, Isam2* smoother,
                      ReplayResult* result, const ReplayOptions& options = {});

// The initial guess of pose t: the estimate of pose t−1 composed with the
// odometry of step t, or an absolute measurement when the step has no
// odometry to t−1 (the origin when it has neither).
SE2 PredictPose(std::span<const Factor> step_factors, Key t,
                const SE2* previous);

}  // namespace sigmad
