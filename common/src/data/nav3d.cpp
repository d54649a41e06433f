#include "sigmad/data/nav3d.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "data/generator_common.h"
#include "sigmad/data/nav2d.h"
#include "sigmad/data/random.h"
#include "sigmad/error.h"
#include "sigmad/graph/factor.h"
#include "sigmad/lie/se3.h"
#include "sigmad/lie/so2.h"

namespace sigmad {
namespace {

// Paths start this far inside the walls, floor and ceiling ...
constexpr double kStartMargin = 15.0;
constexpr double kStartHeightMargin = 8.0;
// ... and steer back once closer than these to them.
constexpr double kSteerMargin = 10.0;
constexpr double kSteerHeightMargin = 6.0;
// The turn rate: nav2d's walk and steering (nav2d.cpp).
constexpr double kMaxTurnRate = 0.35;
constexpr double kTurnRateDecay = 0.95;
constexpr double kTurnRateNoise = 0.02;
constexpr double kSteerGain = 1.0;
constexpr double kMaxSteerChange = 0.2;
// The flight-path angle: γₜ₊₁ = kClimbDecay γₜ + kClimbNoise N(0, 1) in the
// open, stationary standard deviation ≈ 0.064 rad; near the floor or the
// ceiling it moves toward ±kSteerClimb by at most kMaxClimbChange a step.
constexpr double kClimbDecay = 0.95;
constexpr double kClimbNoise = 0.02;
constexpr double kSteerClimb = 0.2;
constexpr double kMaxClimbChange = 0.05;

constexpr double kCentreX = 0.5 * (kNav3dXMin + kNav3dXMax);
constexpr double kCentreY = 0.5 * (kNav3dYMin + kNav3dYMax);

double DistanceToWall(const Vector3& t) {
  return std::min({t.x() - kNav3dXMin, kNav3dXMax - t.x(), t.y() - kNav3dYMin,
                   kNav3dYMax - t.y()});
}

// The drone's state between poses.
struct Flight {
  Vector3 t;
  double yaw = 0.0;
  double turn = 0.0;   // ω, rad per step
  double climb = 0.0;  // γ, rad

  SE3 Pose() const {
    return SE3(t, SO3::FromRollPitchYaw(kNav3dBank * turn, -climb, yaw));
  }

  // One step: ahead along the velocity, then the new ω and γ.
  void Advance(double turn_noise, double climb_noise) {
    t += Vector3(std::cos(climb) * std::cos(yaw),
                 std::cos(climb) * std::sin(yaw), std::sin(climb));
    yaw = WrapAngle(yaw + turn);
    if (DistanceToWall(t) < kSteerMargin) {
      const double bearing = std::atan2(kCentreY - t.y(), kCentreX - t.x());
      const double target = std::clamp(kSteerGain * WrapAngle(bearing - yaw),
                                       -kMaxTurnRate, kMaxTurnRate);
      turn += std::clamp(target - turn, -kMaxSteerChange, kMaxSteerChange);
    } else {
      turn = kTurnRateDecay * turn + kTurnRateNoise * turn_noise;
    }
    turn = std::clamp(turn, -kMaxTurnRate, kMaxTurnRate);
    const double floor = t.z() - kNav3dZMin;
    const double ceiling = kNav3dZMax - t.z();
    if (std::min(floor, ceiling) < kSteerHeightMargin) {
      const double target = floor < ceiling ? kSteerClimb : -kSteerClimb;
      climb += std::clamp(target - climb, -kMaxClimbChange, kMaxClimbChange);
    } else {
      climb = kClimbDecay * climb + kClimbNoise * climb_noise;
    }
    climb = std::clamp(climb, -kNav3dMaxClimb, kNav3dMaxClimb);
  }
};

std::vector<SE3> GeneratePath(Rng& rng, int steps) {
  Flight flight;
  flight.t =
      Vector3(rng.Uniform(kNav3dXMin + kStartMargin, kNav3dXMax - kStartMargin),
              rng.Uniform(kNav3dYMin + kStartMargin, kNav3dYMax - kStartMargin),
              rng.Uniform(kNav3dZMin + kStartHeightMargin,
                          kNav3dZMax - kStartHeightMargin));
  flight.yaw = rng.Uniform(-std::numbers::pi, std::numbers::pi);
  std::vector<SE3> path;
  path.reserve(static_cast<std::size_t>(steps));
  for (int k = 0; k < steps; ++k) {
    path.push_back(flight.Pose());
    // Two draws per step whichever branch runs: the stream stays aligned.
    const double turn_noise = rng.Normal();
    const double climb_noise = rng.Normal();
    flight.Advance(turn_noise, climb_noise);
  }
  return path;
}

// The motion odometry measures before its noise: the true one, or with the
// translation scaled by (1 + b) and the rotation turned by d about z.
SE3 MeasuredMotion(const SE3& motion, const Nav2dMisspecification& m) {
  if (m.odom_scale_bias == 0.0 && m.odom_heading_drift == 0.0) return motion;
  return SE3((1.0 + m.odom_scale_bias) * motion.translation(),
             motion.rotation() *
                 SO3::FromRollPitchYaw(0.0, 0.0, m.odom_heading_drift));
}

Trajectory GenerateRun(const Nav3dOptions& options, int k) {
  const auto stream = static_cast<std::uint64_t>(k);
  Rng path_rng = Rng::ForStream(options.seed, stream, 0);
  Rng noise_rng = Rng::ForStream(options.seed, stream, 1);
  const Nav2dMisspecification& m = options.misspecification;
  GpsNoise<6> gps_draws(options.gps_sigmas, m.gps_correlation,
                        m.gps_outlier_dof);
  const DiagonalNoise odom_noise(options.odom_sigmas);
  const DiagonalNoise gps_noise(options.gps_sigmas);

  Trajectory trajectory;
  trajectory.name = GeneratedTrajectoryName(k);
  trajectory.pose_kind = VariableKind::kPose3;
  trajectory.ground_truth3 = GeneratePath(path_rng, options.steps);
  const std::vector<SE3>& gt = trajectory.ground_truth3;
  std::vector<Factor> step;
  for (int t = 0; t < options.steps; ++t) {
    const auto key = static_cast<Key>(t);
    step.clear();
    if (t > 0) {
      const SE3 motion = MeasuredMotion(gt[t - 1].Between(gt[t]), m);
      const SE3 z =
          motion * SE3::Exp(ScaledNormal(noise_rng, options.odom_sigmas));
      step.push_back(Factor::Odom3(key - 1, key, z, odom_noise));
    }
    if (t % options.gps_every == 0) {
      const SE3 z = gt[t] * SE3::Exp(gps_draws.Next(noise_rng));
      step.push_back(Factor::Gps3(key, z, gps_noise));
    }
    trajectory.AddStep(step);
  }
  return trajectory;
}

struct Preset {
  const char* name;
  Nav2dMisspecification misspecification;
};

std::vector<Preset> Presets() {
  return {{"d1", {}},
          {"mis",
           {.gps_correlation = 0.9,
            .odom_scale_bias = 0.1,
            .odom_heading_drift = 0.02,
            .gps_outlier_dof = 3.0}}};
}

std::string KnownPresets() { return JoinPresetNames(Presets()); }

}  // namespace

Nav3dOptions Nav3dOptions::Preset(const std::string& name) {
  for (const auto& p : Presets()) {
    if (name == p.name) {
      Nav3dOptions options;
      options.preset = p.name;
      options.misspecification = p.misspecification;
      return options;
    }
  }
  throw InvalidArgumentError("unknown nav3d preset '" + name +
                             "'; known presets: " + KnownPresets());
}

std::vector<std::string> Nav3dOptions::PresetNames() {
  return PresetNamesOf(Presets());
}

ObservationModel Nav3dOptions::GeneratingModel() const {
  ObservationModel model;
  model.Set(FactorType::kOdom3, DiagonalNoise(odom_sigmas));
  model.Set(FactorType::kGps3, DiagonalNoise(gps_sigmas));
  return model;
}

std::string Nav3dOptions::Validate() const {
  const std::vector<std::string> names = PresetNames();
  if (std::find(names.begin(), names.end(), preset) == names.end()) {
    return "unknown nav3d preset '" + preset +
           "'; known presets: " + KnownPresets();
  }
  if (std::string problem = CheckRunSizes(trajectories, steps);
      !problem.empty()) {
    return problem;
  }
  if (gps_every < 1) {
    return "gps_every must be >= 1, got " + std::to_string(gps_every);
  }
  if (std::string problem = CheckSigmas("odom_sigmas", odom_sigmas);
      !problem.empty()) {
    return problem;
  }
  if (std::string problem = CheckSigmas("gps_sigmas", gps_sigmas);
      !problem.empty()) {
    return problem;
  }
  return ValidateNav2dMisspecification(misspecification);
}

Dataset GenerateNav3d(const Nav3dOptions& options) {
  if (std::string problem = options.Validate(); !problem.empty()) {
    throw InvalidArgumentError("nav3d: " + problem);
  }
  Dataset dataset;
  dataset.preset = "nav3d-" + options.preset;
  dataset.seed = options.seed;
  dataset.generating_model = options.GeneratingModel();
  dataset.misspecification = options.misspecification;
  dataset.trajectories.reserve(static_cast<std::size_t>(options.trajectories));
  for (int k = 0; k < options.trajectories; ++k) {
    dataset.trajectories.push_back(GenerateRun(options, k));
  }
  return dataset;
}

}  // namespace sigmad
