// The Plaza range-only robot runs (data/plaza/README.md; Djugash et al.,
// ICRA 2006) as sigmad datasets: wheel odometry (d, 0, dθ) between
// consecutive poses, UWB ranges to four surveyed beacons, RTK GPS ground
// truth of the positions.
//
// Choices made about the data (each one stated in every report):
//  - A range is taken between two poses; it is attached to the next pose
//    (the first whose time is at or after the range's: kNext, the default)
//    or to the nearest one in time (kNearest). With kNearest a range taken
//    just after a pose arrives with the next step, as a late factor.
//  - The ground truth's heading column is not a measurement (on Plaza2 it
//    points backwards), so the dataset says ground_truth_heading = false
//    and poses are judged on x, y only. Each window starts at the ground
//    truth's position with the heading of travel: the direction from its
//    first pose to the first one 2 m away, under a prior of
//    kPlazaStartSigmas. The heading stored with the ground truth is that
//    start integrated with the odometry's heading changes.
//  - Windows are consecutive, non-overlapping runs of `window` poses; a
//    remainder shorter than half a window joins the last one.
//  - Each odometry factor carries the time it spans, in s, as its feature
//    "dt" (Plaza1 0.17-0.23 s, Plaza2 0.008-0.35 s), for models per second
//    (feature log_dt, DESIGN.md §4a).
#pragma once

#include <string>
#include <vector>

#include "sigmad/data/dataset.h"

namespace sigmad {

// The prior on each window's first pose: (x, y, θ) sigmas.
inline constexpr double kPlazaStartSigmas[3] = {0.05, 0.05, 0.05};

// One run as read from its four files.
struct PlazaRun {
  struct Pose {
    double t = 0.0;
    double x = 0.0;
    double y = 0.0;
    double heading = 0.0;  // the column as given (not trusted)
  };
  struct Odometry {
    double t = 0.0;
    double distance = 0.0;
    double heading_change = 0.0;
  };
  struct Range {
    double t = 0.0;
    int beacon = 0;
    double range = 0.0;
  };
  std::string name;
  std::vector<Pose> ground_truth;
  std::vector<Odometry> odometry;  // odometry[i]: pose i → pose i + 1
  std::vector<Range> ranges;
  Beacons beacons;
};

// Reads DIR/NAME_{ground_truth,odometry,ranges,beacons}.txt. Throws IoError
// or ParseError (file:line: what) for a missing file, a malformed line, a
// count mismatch (odometry rows ≠ poses − 1) or a range to an undeclared
// beacon.
PlazaRun ReadPlazaRun(const std::string& dir, const std::string& name);

enum class RangeAttachment { kNext, kNearest };

struct PlazaOptions {
  int window = 500;  // poses per trajectory; 0: the whole run as one
  RangeAttachment attach = RangeAttachment::kNext;
  // The model written as the dataset's: the factors take their sigmas from
  // it. Default: GTSAM's Plaza example settings (odometry 0.05, 0.01, 0.1;
  // range σ 100 under Tukey c = 15; no bias).
  ObservationModel model = DefaultModel();

  static ObservationModel DefaultModel();
  // Empty when usable.
  std::string Validate() const;
};

struct PlazaSummary {
  int windows = 0;
  int poses = 0;
  int ranges = 0;          // attached
  int ranges_dropped = 0;  // taken after the last pose
  int late_ranges = 0;     // attached to a pose before their step
};

// Throws InvalidArgumentError for bad options or a run too short for one
// window.
Dataset PlazaDataset(const PlazaRun& run, const PlazaOptions& options,
                     PlazaSummary* summary = nullptr);

}  // namespace sigmad
