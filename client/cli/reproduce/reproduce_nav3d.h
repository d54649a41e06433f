// `sigmactl reproduce --nav3d`: Table I's shape in three dimensions (issue
// 26). Per preset, nav3d-d1 (well specified) and nav3d-mis (odometry scale
// bias and yaw drift, correlated heavy-tailed gps: nav3d.h), 5 × 100
// training and 20 × 300 test steps; rows oracle (the generating sigmas),
// mle (closed form at the ground truth), fd and ift (Levenberg-Marquardt
// through the smoother, prior toward the mle) and LEO; test RMSE of
// translation and rotation.
#pragma once

#include <cstdint>
#include <string>

namespace sigmad::cli {

struct Nav3dReproduceFlags {
  int train_trajectories = 5;
  int train_steps = 100;
  int test_trajectories = 20;
  int test_steps = 300;
  int iterations = 30;
  std::uint64_t seed = 1;
  int threads = 0;
  bool json = false;
  std::string out = "reproduce";
};

int RunReproduceNav3d(const Nav3dReproduceFlags& flags);

}  // namespace sigmad::cli
