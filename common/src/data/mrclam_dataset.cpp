#include "sigmad/data/mrclam_dataset.h"

#include <cstdio>
#include <map>
#include <utility>
#include <vector>

#include "sigmad/error.h"

namespace sigmad {
namespace {

// "robotN-WWW", as Plaza names its windows "plaza1-000".
std::string WindowName(int robot, int w) {
  char digits[16];
  std::snprintf(digits, sizeof(digits), "%03d", w);
  return "robot" + std::to_string(robot) + "-" + digits;
}

// Poses [begin, end) of `run` as one trajectory.
// The factor of one landmark reading at pose `key`: unary to the beacon,
// or (SLAM) to the landmark's variable.
Factor LandmarkFactor(const MrclamLandmarkReading& r, Key key,
                      const ObservationModel& model, bool unknown) {
  const DiagonalNoise& noise = model.Get(FactorType::kBearingRange);
  if (unknown) {
    return Factor::BearingRange(key, kMrclamLandmarkKey0 + r.landmark,
                                r.bearing, r.range, noise);
  }
  return Factor::BearingRangeToBeacon(key, r.landmark, r.landmark_xy, r.bearing,
                                      r.range, noise);
}

// SLAM: declares every landmark poses [begin, end) see, in subject order.
void DeclareLandmarks(const MrclamRun& run, long begin, long end,
                      Trajectory* t) {
  std::map<int, Vector2> seen;
  for (const MrclamLandmarkReading& r : run.landmark_readings) {
    if (r.pose >= begin && r.pose < end)
      seen.emplace(r.landmark, r.landmark_xy);
  }
  for (const auto& [subject, xy] : seen) {
    t->AddLandmark({kMrclamLandmarkKey0 + subject, xy});
  }
}

Trajectory WindowTrajectory(const MrclamRun& run, int w, long begin, long end,
                            const MrclamDatasetOptions& options,
                            MrclamDatasetSummary* counts) {
  const ObservationModel& model = options.model;
  const auto modeled = [&](Factor f) {
    f.features.Set(kRobotFeature, run.robot);
    model.Apply(f);
    return f;
  };
  std::vector<std::vector<Factor>> steps(end - begin);
  const DiagonalNoise start_noise(Eigen::Vector3d(
      kMrclamStartSigmas[0], kMrclamStartSigmas[1], kMrclamStartSigmas[2]));
  steps[0].push_back(Factor::Prior(0, run.ground_truth[begin], start_noise));
  for (long k = begin + 1; k < end; ++k) {
    const MrclamOdometry& o = run.odometry[k - 1];
    Factor odom = Factor::Odom(k - 1 - begin, k - begin, o.delta,
                               model.Get(FactorType::kOdom));
    odom.features.Set("dt", o.dt);
    odom.features.Set("v", o.mean_speed);
    odom.features.Set("w", o.mean_turn_rate);
    steps[k - begin].push_back(modeled(odom));
    ++counts->odometry;
  }
  for (const MrclamLandmarkReading& r : run.landmark_readings) {
    if (r.pose < begin || r.pose >= end) continue;
    steps[r.pose - begin].push_back(modeled(
        LandmarkFactor(r, r.pose - begin, model, options.unknown_landmarks)));
    ++counts->landmark_factors;
  }
  for (const MrclamRobotReading& r : run.robot_readings) {
    if (r.pose >= begin && r.pose < end) ++counts->robot_readings_left_out;
  }
  Trajectory t;
  t.name = WindowName(run.robot, w);
  t.ground_truth_heading = true;
  t.ground_truth.assign(run.ground_truth.begin() + begin,
                        run.ground_truth.begin() + end);
  if (options.unknown_landmarks) {
    DeclareLandmarks(run, begin, end, &t);
    counts->landmark_variables += static_cast<long>(t.landmarks().size());
  }
  for (const std::vector<Factor>& step : steps) t.AddStep(step);
  counts->poses += end - begin;
  return t;
}

}  // namespace

ObservationModel MrclamDatasetOptions::HandModel() {
  ObservationModel model;
  model.Set(FactorType::kOdom,
            DiagonalNoise(Eigen::Vector3d(0.01, 0.01, 0.02)));
  model.Set(FactorType::kBearingRange,
            DiagonalNoise(Eigen::Vector2d(0.02, 0.15)));
  return model;
}

std::string MrclamDatasetOptions::Validate() const {
  if (!model.Has(FactorType::kOdom) || !model.Has(FactorType::kBearingRange)) {
    return "the model needs odom and bearing_range sigmas";
  }
  return {};
}

Dataset MrclamToDataset(const std::vector<MrclamRun>& runs,
                        const MrclamLog& log,
                        const MrclamDatasetOptions& options,
                        MrclamDatasetSummary* summary) {
  if (std::string problem = options.Validate(); !problem.empty()) {
    throw InvalidArgumentError("mrclam import: " + problem);
  }
  Dataset dataset;
  dataset.generating_model = options.model;
  if (!options.unknown_landmarks) {
    for (const auto& [subject, landmark] : log.landmarks) {
      dataset.beacons.emplace(subject, landmark.xy);
    }
  }
  MrclamDatasetSummary counts;
  for (const MrclamRun& run : runs) {
    for (std::size_t w = 0; w < run.windows.size(); ++w) {
      const auto [begin, end] = run.windows[w];
      if (options.unknown_landmarks &&
          end - begin >= static_cast<long>(kMrclamLandmarkKey0)) {
        throw InvalidArgumentError(
            "mrclam import: a window of a million poses or more leaves no "
            "keys for the landmarks");
      }
      dataset.trajectories.push_back(WindowTrajectory(
          run, static_cast<int>(w), begin, end, options, &counts));
    }
  }
  counts.trajectories = static_cast<int>(dataset.trajectories.size());
  if (summary) *summary = counts;
  return dataset;
}

}  // namespace sigmad
