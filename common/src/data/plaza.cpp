#include "sigmad/data/plaza.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "sigmad/error.h"

namespace sigmad {
namespace {

// The numbers of each non-comment line of DIR/NAME_SUFFIX.txt, `columns`
// to a line; `line_numbers` gets each row's line in the file.
std::vector<std::vector<double>> ReadColumns(const std::string& path,
                                             int columns,
                                             std::vector<int>* line_numbers) {
  std::ifstream in(path);
  if (!in) throw IoError("cannot open '" + path + "'");
  std::vector<std::vector<double>> rows;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    std::istringstream fields(line);
    std::vector<double> row;
    double value = 0.0;
    while (fields >> value) row.push_back(value);
    if (!fields.eof() || static_cast<int>(row.size()) != columns) {
      throw ParseError(path, number,
                       "expected " + std::to_string(columns) + " numbers");
    }
    for (double v : row) {
      if (!std::isfinite(v)) throw ParseError(path, number, "not finite");
    }
    rows.push_back(std::move(row));
    line_numbers->push_back(number);
  }
  return rows;
}

// The heading of travel at pose `first`: toward the first later pose at
// least 2 m away (the whole run's end if none is).
double TravelHeading(const PlazaRun& run, std::size_t first) {
  const PlazaRun::Pose& a = run.ground_truth[first];
  std::size_t k = first + 1;
  while (k + 1 < run.ground_truth.size() &&
         std::hypot(run.ground_truth[k].x - a.x, run.ground_truth[k].y - a.y) <
             2.0) {
    ++k;
  }
  const PlazaRun::Pose& b =
      run.ground_truth[std::min(k, run.ground_truth.size() - 1)];
  return std::atan2(b.y - a.y, b.x - a.x);
}

// The pose each range is attached to (-1: dropped), by the rule.
std::vector<long> AttachRanges(const PlazaRun& run, RangeAttachment rule) {
  std::vector<double> times;
  for (const PlazaRun::Pose& p : run.ground_truth) times.push_back(p.t);
  std::vector<long> pose(run.ranges.size(), -1);
  for (std::size_t i = 0; i < run.ranges.size(); ++i) {
    const double t = run.ranges[i].t;
    const auto next = std::lower_bound(times.begin(), times.end(), t);
    long k = next == times.end() ? -1 : next - times.begin();
    if (rule == RangeAttachment::kNearest && next != times.begin()) {
      const long previous = (next - times.begin()) - 1;
      if (k < 0 || t - times[previous] < times[k] - t) k = previous;
    }
    pose[i] = k;
  }
  return pose;
}

// The ranges attached to poses [s, e) of a window into the steps they
// arrive with: the first pose at or after the range's time.
void AddRanges(const PlazaRun& run, const std::vector<long>& attached,
               std::size_t s, std::size_t e, const ObservationModel& model,
               std::vector<std::vector<Factor>>* steps, PlazaSummary* counts) {
  for (std::size_t i = 0; i < run.ranges.size(); ++i) {
    const long k = attached[i];
    if (k < 0 || static_cast<std::size_t>(k) < s ||
        static_cast<std::size_t>(k) >= e) {
      continue;
    }
    std::size_t arrival = k;
    while (arrival < e - 1 && run.ground_truth[arrival].t < run.ranges[i].t) {
      ++arrival;
    }
    const PlazaRun::Range& r = run.ranges[i];
    Factor f = Factor::Range(k - s, r.beacon, run.beacons.at(r.beacon), r.range,
                             model.Get(FactorType::kRange));
    model.Apply(f);
    (*steps)[arrival - s].push_back(f);
    ++counts->ranges;
    if (arrival != static_cast<std::size_t>(k)) ++counts->late_ranges;
  }
}

}  // namespace

PlazaRun ReadPlazaRun(const std::string& dir, const std::string& name) {
  PlazaRun run;
  run.name = name;
  const std::string base = dir + "/" + name + "_";
  std::vector<int> lines;
  for (const auto& r : ReadColumns(base + "ground_truth.txt", 4, &lines)) {
    run.ground_truth.push_back({r[0], r[1], r[2], r[3]});
  }
  lines.clear();
  for (const auto& r : ReadColumns(base + "odometry.txt", 3, &lines)) {
    run.odometry.push_back({r[0], r[1], r[2]});
  }
  if (run.ground_truth.size() < 2 ||
      run.odometry.size() + 1 != run.ground_truth.size()) {
    throw ParseError(base + "odometry.txt", 0,
                     "has " + std::to_string(run.odometry.size()) +
                         " rows for " +
                         std::to_string(run.ground_truth.size()) +
                         " poses; expected one per pose after the first");
  }
  lines.clear();
  const std::string beacons_path = base + "beacons.txt";
  for (const auto& r : ReadColumns(beacons_path, 3, &lines)) {
    const int id = static_cast<int>(r[0]);
    if (r[0] != id || id < 0 ||
        !run.beacons.emplace(id, Vector2(r[1], r[2])).second) {
      throw ParseError(beacons_path, lines[run.beacons.size()],
                       "a beacon id must be a distinct integer >= 0");
    }
  }
  lines.clear();
  const std::string ranges_path = base + "ranges.txt";
  const auto rows = ReadColumns(ranges_path, 4, &lines);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const int beacon = static_cast<int>(rows[i][2]);
    if (!run.beacons.contains(beacon) || rows[i][2] != beacon) {
      throw ParseError(ranges_path, lines[i],
                       "beacon " + std::to_string(rows[i][2]) + " is not in " +
                           name + "_beacons.txt");
    }
    if (rows[i][3] < 0.0) {
      throw ParseError(ranges_path, lines[i], "a range must be >= 0");
    }
    run.ranges.push_back({rows[i][0], beacon, rows[i][3]});
  }
  return run;
}

ObservationModel PlazaOptions::DefaultModel() {
  ObservationModel model;
  model.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d(0.05, 0.01, 0.1)));
  model.Set(FactorType::kRange, DiagonalNoise::Isotropic(1, 100.0));
  // c in whitened units, as GTSAM applies its m-estimators.
  model.SetRobust(FactorType::kRange,
                  RobustKernel::Make(RobustKind::kTukey, 15.0));
  return model;
}

std::string PlazaOptions::Validate() const {
  if (window < 0 || window == 1) {
    return "window must be 0 (the whole run) or at least 2 poses";
  }
  if (!model.Has(FactorType::kOdom) || !model.Has(FactorType::kRange)) {
    return "the model needs odom and range sigmas";
  }
  return {};
}

Dataset PlazaDataset(const PlazaRun& run, const PlazaOptions& options,
                     PlazaSummary* summary) {
  if (std::string problem = options.Validate(); !problem.empty()) {
    throw InvalidArgumentError("plaza import: " + problem);
  }
  const std::size_t n = run.ground_truth.size();
  const std::size_t window = options.window == 0 ? n : options.window;
  if (n < window) {
    throw InvalidArgumentError("plaza import: " + run.name + " has " +
                               std::to_string(n) +
                               " poses, fewer than one "
                               "window of " +
                               std::to_string(window));
  }
  // Window starts; a remainder under half a window joins the last.
  std::vector<std::size_t> starts;
  for (std::size_t s = 0; s + window <= n; s += window) starts.push_back(s);
  if (n - (starts.back() + window) >= window / 2 &&
      n > starts.back() + window) {
    starts.push_back(starts.back() + window);
  }
  std::vector<std::size_t> ends(starts.begin() + 1, starts.end());
  ends.push_back(n);

  const std::vector<long> attached = AttachRanges(run, options.attach);
  PlazaSummary counts;
  Dataset dataset;
  dataset.generating_model = options.model;
  dataset.beacons = run.beacons;
  const DiagonalNoise start_noise(Eigen::Vector3d(
      kPlazaStartSigmas[0], kPlazaStartSigmas[1], kPlazaStartSigmas[2]));
  const auto model = [&](Factor f) {
    options.model.Apply(f);
    return f;
  };
  for (std::size_t w = 0; w < starts.size(); ++w) {
    const std::size_t s = starts[w];
    const std::size_t e = ends[w];
    // The factors of each step: pose k's odometry, then the ranges that
    // arrive with it (taken at or before pose k's time, after pose k−1's).
    std::vector<std::vector<Factor>> steps(e - s);
    Trajectory t;
    t.name = run.name + "-" +
             (w < 10    ? "00"
              : w < 100 ? "0"
                        : "") +
             std::to_string(w);
    t.ground_truth_heading = false;
    double heading = TravelHeading(run, s);
    const SE2 start(run.ground_truth[s].x, run.ground_truth[s].y, heading);
    steps[0].push_back(Factor::Prior(0, start, start_noise));
    t.ground_truth.push_back(start);
    for (std::size_t k = s + 1; k < e; ++k) {
      const PlazaRun::Odometry& o = run.odometry[k - 1];
      Factor odom =
          Factor::Odom(k - 1 - s, k - s, SE2(o.distance, 0.0, o.heading_change),
                       options.model.Get(FactorType::kOdom));
      // The time it spans, for models per second (feature log_dt).
      odom.features.Set("dt",
                        run.ground_truth[k].t - run.ground_truth[k - 1].t);
      steps[k - s].push_back(model(odom));
      heading += o.heading_change;
      t.ground_truth.push_back(
          SE2(run.ground_truth[k].x, run.ground_truth[k].y, heading));
    }
    AddRanges(run, attached, s, e, options.model, &steps, &counts);
    for (const std::vector<Factor>& step : steps) t.AddStep(step);
    counts.poses += static_cast<int>(e - s);
    dataset.trajectories.push_back(std::move(t));
  }
  for (long k : attached) counts.ranges_dropped += k < 0 ? 1 : 0;
  counts.windows = static_cast<int>(starts.size());
  if (summary) *summary = counts;
  return dataset;
}

}  // namespace sigmad
