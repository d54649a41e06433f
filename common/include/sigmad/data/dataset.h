// A dataset: many trajectories generated (or recorded) with one observation
// model. Its file form is JSON (proto-json/dataset_json.h, DATASET.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sigmad/data/trajectory.h"
#include "sigmad/graph/observation_model.h"

namespace sigmad {

struct Dataset {
  std::string preset;  // "d1", "d2", ... or empty for recorded data
  std::uint64_t seed = 0;
  // The sigmas the measurements were generated with (the oracle model).
  ObservationModel generating_model;
  std::vector<Trajectory> trajectories;
};

}  // namespace sigmad
