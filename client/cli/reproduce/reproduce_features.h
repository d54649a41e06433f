// `sigmactl reproduce --features`: the synthetic check of feature models
// (issue 12, DESIGN.md §4a). Per seed, nav2d preset h1 (odometry noise
// growing with distance and turn, gps noise with a per-fix quality
// feature) gives 5 × 100 training and 20 × 300 test steps; rows: the
// oracle (the generating φ), the maximum-likelihood fit of the feature
// model, the best homoscedastic model learned through the smoother (fd),
// and the feature model learned through the smoother by fd and by ift.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sigmad::cli {

struct FeatureReproduceFlags {
  std::vector<std::uint64_t> seeds = {1, 2, 3};
  int train_trajectories = 5;
  int train_steps = 100;
  int test_trajectories = 20;
  int test_steps = 300;
  int iterations = 30;
  int threads = 0;
  bool json = false;
};

int RunReproduceFeatures(const FeatureReproduceFlags& flags);

}  // namespace sigmad::cli
