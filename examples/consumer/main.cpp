// Replays a generated d1 trajectory through sigmad's incremental smoother and
// prints its accuracy: the smallest program against the installed package.
#include <cstdio>

#include "sigmad/data/nav2d.h"
#include "sigmad/data/trajectory_metrics.h"
#include "sigmad/solve/trajectory_replay.h"

int main() {
  sigmad::Nav2dOptions options = sigmad::Nav2dOptions::Preset("d1");
  options.steps = 200;
  const sigmad::Dataset dataset = sigmad::GenerateNav2d(options);
  const sigmad::Trajectory& run = dataset.trajectories.front();

  sigmad::Isam2 smoother;
  sigmad::ReplayResult result;
  sigmad::ReplayTrajectory(run, nullptr, &smoother, &result);
  const sigmad::TrajectoryErrors errors =
      sigmad::CompareTrajectories(result.smoothed, run.ground_truth);
  std::printf("consumer: %zu poses, rmse_t %.3f m, rmse_r %.4f rad\n",
              result.smoothed.size(), errors.rmse_t, errors.rmse_r);
  return errors.rmse_t < 1.0 ? 0 : 1;
}
