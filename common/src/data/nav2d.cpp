#include "sigmad/data/nav2d.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <sstream>

#include "data/generator_common.h"
#include "sigmad/data/random.h"
#include "sigmad/error.h"
#include "sigmad/graph/factor.h"
#include "sigmad/lie/se2.h"

namespace sigmad {
namespace {

// Paths start at least this far inside the border ...
constexpr double kStartMargin = 15.0;
// ... and steer back toward the centre once closer than this to it.
constexpr double kSteerMargin = 10.0;
// Away from the border, ω is a mean-reverting bounded random walk:
// ωₜ₊₁ = clamp(kTurnRateDecay ωₜ + kTurnRateNoise N(0, 1)), stationary
// standard deviation ≈ 0.064 rad/step (turning radius ~15 m).
constexpr double kTurnRateDecay = 0.95;
constexpr double kTurnRateNoise = 0.02;
// Near the border ω moves toward kSteerGain × (heading error to the centre),
// clamped to kNav2dMaxTurnRate, by at most kMaxSteerChange per step. With
// these values 3000 seeds × 5 runs × 2000 steps never come closer
// to the border than 2.2 m (the unit test checks a subset).
constexpr double kSteerGain = 1.0;
constexpr double kMaxSteerChange = 0.2;

constexpr double kCentreX = 0.5 * (kNav2dXMin + kNav2dXMax);
constexpr double kCentreY = 0.5 * (kNav2dYMin + kNav2dYMax);

struct PresetSigmas {
  const char* name;
  Eigen::Vector3d odom;
  Eigen::Vector3d gps;
  // Heteroscedastic presets: w_dist, w_turn, step spread, w_quality.
  double odom_dist_weight = 0.0;
  double odom_turn_weight = 0.0;
  double step_length_spread = 0.0;
  double gps_quality_weight = 0.0;
};

std::vector<PresetSigmas> Presets() {
  return {{"d1", {0.1, 0.1, 0.1}, {1.0, 1.0, 0.1}},
          {"d2", {1.0, 2.0, 0.1}, {2.0, 1.0, 0.1}},
          {"h1", {0.01, 0.01, 0.004}, {0.5, 0.5, 0.05}, 1.0, 3.0, 0.5, 1.5}};
}

std::string KnownPresets() { return JoinPresetNames(Presets()); }

// The shortest text that reads back as `value` ("0.1", "nan", "-inf").
std::string Shortest(double value) {
  std::array<char, 32> buffer;
  const auto result =
      std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

double DistanceToBorder(const SE2& pose) {
  return std::min({pose.x() - kNav2dXMin, kNav2dXMax - pose.x(),
                   pose.y() - kNav2dYMin, kNav2dYMax - pose.y()});
}

// The ground-truth path: `steps` poses, each 1 m (or a length drawn from
// U[1 − spread, 1 + spread] from `lengths`) ahead of the previous one and
// turned by ωₜ.
std::vector<SE2> GeneratePath(Rng& rng, int steps, double spread,
                              Rng& lengths) {
  std::vector<SE2> path;
  path.reserve(static_cast<std::size_t>(steps));
  const double x0 =
      rng.Uniform(kNav2dXMin + kStartMargin, kNav2dXMax - kStartMargin);
  const double y0 =
      rng.Uniform(kNav2dYMin + kStartMargin, kNav2dYMax - kStartMargin);
  const double theta0 = rng.Uniform(-std::numbers::pi, std::numbers::pi);
  path.emplace_back(x0, y0, theta0);
  double omega = 0.0;
  for (int t = 1; t < steps; ++t) {
    const SE2 pose = path.back();
    // One draw per step whichever branch runs: the stream stays aligned.
    const double noise = rng.Normal();
    if (DistanceToBorder(pose) < kSteerMargin) {
      const double bearing =
          std::atan2(kCentreY - pose.y(), kCentreX - pose.x());
      const double error = WrapAngle(bearing - pose.theta());
      const double target =
          std::clamp(kSteerGain * error, -kNav2dMaxTurnRate, kNav2dMaxTurnRate);
      omega += std::clamp(target - omega, -kMaxSteerChange, kMaxSteerChange);
    } else {
      omega = kTurnRateDecay * omega + kTurnRateNoise * noise;
    }
    omega = std::clamp(omega, -kNav2dMaxTurnRate, kNav2dMaxTurnRate);
    const double length =
        spread == 0.0
            ? kNav2dStepLength
            : kNav2dStepLength * lengths.Uniform(1.0 - spread, 1.0 + spread);
    const SE2 next = pose * SE2(length, 0.0, omega);
    // Renormalize the rotation so that thousands of compositions do not
    // drift off the unit circle.
    path.emplace_back(next.translation(), SO2::FromCosSin(next.rotation().c(),
                                                          next.rotation().s()));
  }
  return path;
}

// The motion odometry measures before its noise: the true one, or with the
// translation scaled by (1 + b) and the rotation turned by d. Untouched
// (bit for bit) when both are zero.
SE2 MeasuredMotion(const SE2& motion, const Nav2dOptions& options) {
  if (options.odom_scale_bias == 0.0 && options.odom_heading_drift == 0.0) {
    return motion;
  }
  return SE2((1.0 + options.odom_scale_bias) * motion.translation(),
             motion.rotation() * SO2(options.odom_heading_drift));
}

// exp(w_dist · ‖t‖ + w_turn · |θ|) of a relative motion (1 when off).
double OdomGrowth(const SE2& motion, const Nav2dOptions& options) {
  if (options.odom_dist_weight == 0.0 && options.odom_turn_weight == 0.0) {
    return 1.0;
  }
  return std::exp(options.odom_dist_weight * motion.translation().norm() +
                  options.odom_turn_weight * std::abs(motion.theta()));
}

// The odometry z = m ∘ Exp(g(z) n) whose growth g is that of z itself (the
// features a model reads from it), by fixed-point iteration from g(m), or
// nothing where the iteration finds none near g(m) (a draw whose noise would
// feed on itself: the caller draws again). Bit for bit m ∘ Exp(n) when the
// weights are off.
std::optional<SE2> MeasureOdometry(const SE2& m, const Vector3& n,
                                   const Nav2dOptions& options) {
  constexpr int kMaxIterations = 60;
  const double g0 = OdomGrowth(m, options);
  double g = g0;
  SE2 z = m * SE2::Exp(g * n);
  if (g == 1.0) return z;
  for (int i = 0; i < kMaxIterations; ++i) {
    const double next = OdomGrowth(z, options);
    if (std::abs(next - g) <= 1e-13 * g) return z;
    if (next > 4.0 * g0) return std::nullopt;
    g = next;
    z = m * SE2::Exp(g * n);
  }
  return std::nullopt;
}

// Trajectory k: its path, then odometry and gps measured along it.
Trajectory GenerateRun(const Nav2dOptions& options, int k,
                       const Dataset& dataset) {
  const auto stream = static_cast<std::uint64_t>(k);
  Rng path_rng = Rng::ForStream(options.seed, stream, 0);
  Rng noise_rng = Rng::ForStream(options.seed, stream, 1);
  Rng length_rng = Rng::ForStream(options.seed, stream, 2);
  Rng quality_rng = Rng::ForStream(options.seed, stream, 3);
  GpsNoise<3> gps_draws(options.gps_sigmas, options.gps_correlation,
                        options.gps_outlier_dof);
  const DiagonalNoise odom_noise(options.odom_sigmas);
  const DiagonalNoise gps_noise(options.gps_sigmas);

  Trajectory trajectory;
  trajectory.name = GeneratedTrajectoryName(k);
  trajectory.ground_truth = GeneratePath(
      path_rng, options.steps, options.step_length_spread, length_rng);
  const std::vector<SE2>& gt = trajectory.ground_truth;
  std::vector<Factor> step;
  for (int t = 0; t < options.steps; ++t) {
    const auto key = static_cast<Key>(t);
    step.clear();
    if (t > 0) {
      const SE2 motion = MeasuredMotion(gt[t - 1].Between(gt[t]), options);
      std::optional<SE2> z;
      while (!z) {
        z = MeasureOdometry(
            motion, ScaledNormal(noise_rng, options.odom_sigmas), options);
      }
      step.push_back(Factor::Odom(key - 1, key, *z, odom_noise));
    }
    double growth = 1.0;
    Factor gps = Factor::Gps(key, SE2(), gps_noise);
    if (options.gps_quality_weight != 0.0) {
      const double quality = quality_rng.Uniform();
      gps.features.Set("quality", quality);
      growth = std::exp(options.gps_quality_weight * quality);
    }
    gps.z = gt[t] * SE2::Exp(growth * gps_draws.Next(noise_rng));
    step.push_back(gps);
    // Each factor's noise: the generating model evaluated for it.
    if (options.Heteroscedastic()) {
      for (Factor& f : step) dataset.generating_model.Apply(f);
    }
    trajectory.AddStep(step);
  }
  return trajectory;
}

}  // namespace

std::string Nav2dOptions::Validate() const {
  const std::vector<std::string> names = PresetNames();
  if (std::find(names.begin(), names.end(), preset) == names.end()) {
    return "unknown nav2d preset '" + preset +
           "'; known presets: " + KnownPresets();
  }
  if (std::string problem = CheckRunSizes(trajectories, steps);
      !problem.empty()) {
    return problem;
  }
  if (std::string problem = CheckSigmas("odom_sigmas", odom_sigmas);
      !problem.empty()) {
    return problem;
  }
  if (std::string problem = CheckSigmas("gps_sigmas", gps_sigmas);
      !problem.empty()) {
    return problem;
  }
  if (!(step_length_spread >= 0.0 && step_length_spread < 1.0)) {
    return "step_length_spread must be in [0, 1), got " +
           Shortest(step_length_spread);
  }
  for (double w : {odom_dist_weight, odom_turn_weight, gps_quality_weight}) {
    if (!std::isfinite(w) || std::abs(w) > 10.0) {
      return "feature weights must be finite with |w| <= 10, got " +
             Shortest(w);
    }
  }
  return ValidateNav2dMisspecification(Misspecification());
}

bool Nav2dOptions::Heteroscedastic() const {
  return odom_dist_weight != 0.0 || odom_turn_weight != 0.0 ||
         gps_quality_weight != 0.0;
}

ObservationModel Nav2dOptions::GeneratingModel() const {
  ObservationModel model;
  model.Set(FactorType::kOdom, DiagonalNoise(odom_sigmas));
  model.Set(FactorType::kGps, DiagonalNoise(gps_sigmas));
  const auto term = [&](FactorType type, const char* feature, double w) {
    if (w == 0.0) return;
    for (int d = 0; d < 3; ++d) {
      model.SetFeatureWeight(type, Quantity::kSigma, d, Feature::Parse(feature),
                             w);
    }
  };
  term(FactorType::kOdom, "dist", odom_dist_weight);
  term(FactorType::kOdom, "turn", odom_turn_weight);
  term(FactorType::kGps, "quality", gps_quality_weight);
  return model;
}

Nav2dMisspecification Nav2dOptions::Misspecification() const {
  Nav2dMisspecification m;
  m.gps_correlation = gps_correlation;
  m.odom_scale_bias = odom_scale_bias;
  m.odom_heading_drift = odom_heading_drift;
  m.gps_outlier_dof = gps_outlier_dof;
  return m;
}

std::string ValidateNav2dMisspecification(const Nav2dMisspecification& m) {
  if (!(m.gps_correlation >= 0.0 && m.gps_correlation < 1.0)) {
    return "gps_correlation must be in [0, 1), got " +
           Shortest(m.gps_correlation);
  }
  if (!(std::abs(m.odom_scale_bias) < 0.5)) {
    return "odom_scale_bias must be finite with |b| < 0.5, got " +
           Shortest(m.odom_scale_bias);
  }
  if (!std::isfinite(m.odom_heading_drift)) {
    return "odom_heading_drift must be finite, got " +
           Shortest(m.odom_heading_drift);
  }
  if (m.gps_outlier_dof != 0.0 &&
      !(m.gps_outlier_dof > 2.0 && std::isfinite(m.gps_outlier_dof))) {
    return "gps_outlier_dof must be 0 (Gaussian) or finite and > 2, got " +
           Shortest(m.gps_outlier_dof);
  }
  return {};
}

Nav2dOptions Nav2dOptions::Preset(const std::string& name) {
  for (const PresetSigmas& p : Presets()) {
    if (name == p.name) {
      Nav2dOptions options;
      options.preset = p.name;
      options.odom_sigmas = p.odom;
      options.gps_sigmas = p.gps;
      options.odom_dist_weight = p.odom_dist_weight;
      options.odom_turn_weight = p.odom_turn_weight;
      options.step_length_spread = p.step_length_spread;
      options.gps_quality_weight = p.gps_quality_weight;
      return options;
    }
  }
  throw InvalidArgumentError("unknown nav2d preset '" + name +
                             "'; known presets: " + KnownPresets());
}

std::vector<std::string> Nav2dOptions::PresetNames() {
  return PresetNamesOf(Presets());
}

Dataset GenerateNav2d(const Nav2dOptions& options) {
  if (std::string problem = options.Validate(); !problem.empty()) {
    throw InvalidArgumentError("nav2d: " + problem);
  }
  Dataset dataset;
  dataset.preset = options.preset;
  dataset.seed = options.seed;
  dataset.generating_model = options.GeneratingModel();
  dataset.misspecification = options.Misspecification();
  dataset.trajectories.reserve(static_cast<std::size_t>(options.trajectories));
  for (int k = 0; k < options.trajectories; ++k) {
    dataset.trajectories.push_back(GenerateRun(options, k, dataset));
  }
  return dataset;
}

}  // namespace sigmad
