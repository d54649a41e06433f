// BeaconRun (beacon_run.h) as SLAM: the same measurements, each landmark a
// 2D point variable of the trajectory (key kSlamLandmarkKey0 + its id, its
// survey as truth) that its readings name, in place of a surveyed beacon.
#pragma once

#include <map>
#include <vector>

#include "beacon_run.h"

namespace sigmad::testing {

inline constexpr Key kSlamLandmarkKey0 = 1000;

inline Trajectory AsSlam(const Trajectory& run) {
  Trajectory t;
  t.name = run.name + "-slam";
  t.ground_truth = run.ground_truth;
  t.ground_truth_heading = run.ground_truth_heading;
  std::map<int, Vector2> seen;
  for (const Factor& f : run.factors()) {
    if (f.ToBeacon()) seen.emplace(f.beacon, f.beacon_xy());
  }
  for (const auto& [id, xy] : seen) {
    t.AddLandmark({kSlamLandmarkKey0 + static_cast<Key>(id), xy});
  }
  for (std::size_t k = 0; k < run.num_steps(); ++k) {
    std::vector<Factor> step;
    for (const Factor& f : run.StepFactors(k)) {
      if (!f.ToBeacon()) {
        step.push_back(f);
        continue;
      }
      Factor g = Factor::BearingRange(
          f.keys[0], kSlamLandmarkKey0 + static_cast<Key>(f.beacon), f.z_xy.x(),
          f.z_xy.y(), f.noise);
      g.features = f.features;
      step.push_back(g);
    }
    t.AddStep(step);
  }
  return t;
}

}  // namespace sigmad::testing
