#include "sigmad/data/city.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <unordered_map>
#include <vector>

#include "data/generator_common.h"
#include "sigmad/data/random.h"
#include "sigmad/error.h"
#include "sigmad/graph/factor.h"
#include "sigmad/lie/se2.h"

namespace sigmad {
namespace {

// Headings 0 … 3 are east, north, west, south: a turn left adds 1 (mod 4).
constexpr std::array<int, 4> kDx = {1, 0, -1, 0};
constexpr std::array<int, 4> kDy = {0, 1, 0, -1};

// Positions are whole metres on the streets; the ground truth is built from
// them (exact cos and sin of the heading), so thousands of steps never drift
// off the grid.
struct GridPose {
  std::int64_t x = 0;
  std::int64_t y = 0;
  int heading = 0;

  SE2 Pose() const {
    return SE2(Vector2(static_cast<double>(x), static_cast<double>(y)),
               SO2::FromCosSin(kDx[heading], kDy[heading]));
  }
};

class Grid {
 public:
  Grid(int blocks, double block_length)
      : block_(static_cast<std::int64_t>(block_length)),
        side_(static_cast<std::int64_t>(blocks) * block_) {}

  std::int64_t block() const { return block_; }
  bool IsIntersection(std::int64_t x, std::int64_t y) const {
    return x % block_ == 0 && y % block_ == 0;
  }
  // Whether one step from (x, y) along `heading` stays in the city.
  bool Inside(std::int64_t x, std::int64_t y, int heading) const {
    const std::int64_t nx = x + kDx[heading];
    const std::int64_t ny = y + kDy[heading];
    return nx >= 0 && nx <= side_ && ny >= 0 && ny <= side_;
  }

 private:
  std::int64_t block_;
  std::int64_t side_;
};

// An index in [0, n) from one uniform draw.
int Pick(Rng& rng, int n) {
  const int i = static_cast<int>(rng.Uniform() * n);
  return i < n ? i : n - 1;
}

// The ground-truth path: a random start at an intersection, then 1 m steps,
// a random choice of street at each intersection reached.
std::vector<SE2> GeneratePath(Rng& rng, const CityOptions& options) {
  const Grid grid(options.blocks, options.block_length);
  std::vector<SE2> path;
  path.reserve(static_cast<std::size_t>(options.steps));

  GridPose at;
  at.x = Pick(rng, options.blocks + 1) * grid.block();
  at.y = Pick(rng, options.blocks + 1) * grid.block();
  std::array<int, 4> choices{};
  int n = 0;
  for (int heading = 0; heading < 4; ++heading) {
    if (grid.Inside(at.x, at.y, heading)) choices[n++] = heading;
  }
  at.heading = choices[Pick(rng, n)];
  path.push_back(at.Pose());

  for (int t = 1; t < options.steps; ++t) {
    at.x += kDx[at.heading];
    at.y += kDy[at.heading];
    if (grid.IsIntersection(at.x, at.y)) {
      // Straight, left, right: those that stay inside, drawn uniformly.
      n = 0;
      for (int turn : {0, 1, 3}) {
        const int heading = (at.heading + turn) % 4;
        if (grid.Inside(at.x, at.y, heading)) choices[n++] = heading;
      }
      if (n == 0) {
        // A dead end: back the way it came. A full grid has none (every
        // intersection joins at least two streets); kept for safety.
        at.heading = (at.heading + 2) % 4;
      } else {
        at.heading = choices[Pick(rng, n)];
      }
    }
    path.push_back(at.Pose());
  }
  return path;
}

// The positions visited and when, for finding revisits in O(1): a hash of
// the grid's 1 m cells. Positions are whole metres, so two distinct ones
// are at least 1 m apart and "within kCityLoopRadius = 0.5 m" means "in the
// same cell".
class VisitIndex {
 public:
  explicit VisitIndex(std::size_t expected) { visits_.reserve(expected); }

  // The most recent earlier step at `pose`'s position at least
  // kCityMinLoopGap steps before t, or −1. Scans back over the visits of the
  // last kCityMinLoopGap steps only, of which there are at most a few.
  int RevisitOf(const SE2& pose, int t) const {
    const auto it = visits_.find(CellOf(pose));
    if (it == visits_.end()) return -1;
    const std::vector<int>& steps = it->second;
    for (auto s = steps.rbegin(); s != steps.rend(); ++s) {
      if (t - *s >= kCityMinLoopGap) return *s;
    }
    return -1;
  }

  void Add(const SE2& pose, int t) { visits_[CellOf(pose)].push_back(t); }

 private:
  static std::uint64_t CellOf(const SE2& pose) {
    // Both coordinates are in [0, kCityMaxSide] ⊂ [0, 2³²).
    const auto x = static_cast<std::uint64_t>(std::llround(pose.x()));
    const auto y = static_cast<std::uint64_t>(std::llround(pose.y()));
    return x << 32 | y;
  }

  std::unordered_map<std::uint64_t, std::vector<int>> visits_;
};

std::string TrajectoryName(int k) {
  char name[32];
  std::snprintf(name, sizeof(name), "city-%03d", k);
  return name;
}

}  // namespace

std::string CityOptions::Validate() const {
  if (trajectories < 1) {
    return "trajectories must be >= 1, got " + std::to_string(trajectories);
  }
  if (steps < 1) {
    return "steps (poses per trajectory) must be >= 1, got " +
           std::to_string(steps);
  }
  if (blocks < 1) {
    return "blocks (the city is blocks x blocks city blocks) must be >= 1, "
           "got " +
           std::to_string(blocks);
  }
  if (!std::isfinite(block_length) || block_length < 1.0 ||
      block_length != std::floor(block_length)) {
    std::ostringstream out;
    out << "block_length must be a whole number of metres >= 1 (the robot "
           "drives 1 m steps from intersection to intersection), got "
        << block_length;
    return out.str();
  }
  if (blocks * block_length > kCityMaxSide) {
    std::ostringstream out;
    out << "the city's side blocks * block_length must be <= " << kCityMaxSide
        << " m, got " << blocks << " * " << block_length << " = "
        << blocks * block_length << " m; use fewer or shorter blocks";
    return out.str();
  }
  if (std::string problem = CheckSigmas("odom_sigmas", odom_sigmas);
      !problem.empty()) {
    return problem;
  }
  if (std::string problem = CheckSigmas("loop_sigmas", loop_sigmas);
      !problem.empty()) {
    return problem;
  }
  if (!(loop_probability >= 0.0 && loop_probability <= 1.0)) {
    std::ostringstream out;
    out << "loop_probability must be in [0, 1], got " << loop_probability;
    return out.str();
  }
  return {};
}

Dataset GenerateCity(const CityOptions& options) {
  if (std::string problem = options.Validate(); !problem.empty()) {
    throw InvalidArgumentError("city: " + problem);
  }
  const DiagonalNoise odom_noise(options.odom_sigmas);
  const DiagonalNoise loop_noise(options.loop_sigmas);
  const DiagonalNoise prior_noise =
      DiagonalNoise::Isotropic(3, kCityPriorSigma);

  Dataset dataset;
  dataset.preset = "city";
  dataset.seed = options.seed;
  dataset.generating_model.Set(FactorType::kOdom, odom_noise);
  dataset.generating_model.Set(FactorType::kBetween, loop_noise);
  dataset.trajectories.reserve(static_cast<std::size_t>(options.trajectories));

  for (int k = 0; k < options.trajectories; ++k) {
    const auto stream = static_cast<std::uint64_t>(k);
    Rng path_rng = Rng::ForStream(options.seed, stream, 0);
    Rng noise_rng = Rng::ForStream(options.seed, stream, 1);
    Rng loop_rng = Rng::ForStream(options.seed, stream, 2);

    Trajectory trajectory;
    trajectory.name = TrajectoryName(k);
    trajectory.ground_truth = GeneratePath(path_rng, options);
    const std::vector<SE2>& gt = trajectory.ground_truth;
    VisitIndex visits(static_cast<std::size_t>(options.steps));

    std::vector<Factor> step;
    for (int t = 0; t < options.steps; ++t) {
      const auto key = static_cast<Key>(t);
      step.clear();
      if (t == 0) {
        step.push_back(Factor::Prior(key, gt[0], prior_noise));
      } else {
        const SE2 motion = gt[t - 1].Between(gt[t]);
        const SE2 z =
            motion * SE2::Exp(ScaledNormal(noise_rng, options.odom_sigmas));
        step.push_back(Factor::Odom(key - 1, key, z, odom_noise));
      }
      if (const int j = visits.RevisitOf(gt[t], t); j >= 0) {
        // Noise and decision are drawn for every revisit, kept or not.
        const SE2 relative = gt[j].Between(gt[t]);
        const SE2 z =
            relative * SE2::Exp(ScaledNormal(noise_rng, options.loop_sigmas));
        if (loop_rng.Uniform() < options.loop_probability) {
          step.push_back(
              Factor::Between(static_cast<Key>(j), key, z, loop_noise));
        }
      }
      visits.Add(gt[t], t);
      trajectory.AddStep(step);
    }
    dataset.trajectories.push_back(std::move(trajectory));
  }
  return dataset;
}

}  // namespace sigmad
