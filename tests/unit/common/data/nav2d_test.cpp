#include "sigmad/data/nav2d.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "sigmad/error.h"
#include "sigmad/graph/factor.h"
#include "sigmad/lie/se2.h"

namespace sigmad {
namespace {

Nav2dOptions Options(const std::string& preset, int trajectories, int steps,
                     std::uint64_t seed) {
  Nav2dOptions options = Nav2dOptions::Preset(preset);
  options.trajectories = trajectories;
  options.steps = steps;
  options.seed = seed;
  return options;
}

// Bitwise equality of everything the generator produces.
void ExpectSameTrajectory(const Trajectory& a, const Trajectory& b) {
  EXPECT_EQ(a.name, b.name);
  ASSERT_EQ(a.ground_truth.size(), b.ground_truth.size());
  for (std::size_t t = 0; t < a.ground_truth.size(); ++t) {
    ASSERT_EQ(a.ground_truth[t].Vector(), b.ground_truth[t].Vector()) << t;
  }
  ASSERT_EQ(a.num_steps(), b.num_steps());
  ASSERT_EQ(a.num_factors(), b.num_factors());
  for (std::size_t i = 0; i < a.num_factors(); ++i) {
    const Factor& fa = a.factors()[i];
    const Factor& fb = b.factors()[i];
    ASSERT_EQ(fa.type, fb.type) << i;
    ASSERT_EQ(fa.keys, fb.keys) << i;
    ASSERT_EQ(fa.z.Vector(), fb.z.Vector()) << i;
    ASSERT_EQ(fa.noise.sigmas(), fb.noise.sigmas()) << i;
  }
}

bool SameGroundTruth(const Trajectory& a, const Trajectory& b) {
  if (a.ground_truth.size() != b.ground_truth.size()) return false;
  for (std::size_t t = 0; t < a.ground_truth.size(); ++t) {
    if (a.ground_truth[t].Vector() != b.ground_truth[t].Vector()) {
      return false;
    }
  }
  return true;
}

// The noise n of every odometry (or gps) measurement: z = true ∘ Exp(n), so
// Log(z⁻¹ ∘ true) = −n; the sign does not matter for the statistics.
std::vector<Vector3> Noise(const Dataset& dataset, FactorType type) {
  std::vector<Vector3> noise;
  for (const Trajectory& trajectory : dataset.trajectories) {
    const std::vector<SE2>& gt = trajectory.ground_truth;
    for (const Factor& f : trajectory.factors()) {
      if (f.type != type) continue;
      const SE2 truth = type == FactorType::kOdom
                            ? gt[f.keys[0]].Between(gt[f.keys[1]])
                            : gt[f.keys[0]];
      noise.push_back(f.z.Inverse().Compose(truth).Log());
    }
  }
  return noise;
}

TEST(Nav2dTest, DeterministicFromSeed) {
  const Dataset a = GenerateNav2d(Options("d1", 3, 200, 11));
  const Dataset b = GenerateNav2d(Options("d1", 3, 200, 11));
  ASSERT_EQ(a.trajectories.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    ExpectSameTrajectory(a.trajectories[k], b.trajectories[k]);
  }
}

TEST(Nav2dTest, DifferentSeedsAndTrajectoriesDiffer) {
  const Dataset a = GenerateNav2d(Options("d1", 2, 50, 1));
  const Dataset b = GenerateNav2d(Options("d1", 2, 50, 2));
  EXPECT_FALSE(SameGroundTruth(a.trajectories[0], b.trajectories[0]));
  EXPECT_FALSE(SameGroundTruth(a.trajectories[1], b.trajectories[1]));
  EXPECT_FALSE(SameGroundTruth(a.trajectories[0], a.trajectories[1]));
  EXPECT_NE(a.trajectories[0].factors()[0].z.Vector(),
            b.trajectories[0].factors()[0].z.Vector());
}

TEST(Nav2dTest, ShorterAndFewerRunsArePrefixes) {
  const Dataset big = GenerateNav2d(Options("d2", 4, 300, 5));
  const Dataset small = GenerateNav2d(Options("d2", 2, 120, 5));
  for (int k = 0; k < 2; ++k) {
    const Trajectory& b = big.trajectories[k];
    const Trajectory& s = small.trajectories[k];
    for (std::size_t t = 0; t < s.num_steps(); ++t) {
      ASSERT_EQ(s.ground_truth[t].Vector(), b.ground_truth[t].Vector());
      ASSERT_EQ(s.StepFactors(t).size(), b.StepFactors(t).size());
      for (std::size_t i = 0; i < s.StepFactors(t).size(); ++i) {
        ASSERT_EQ(s.StepFactors(t)[i].z.Vector(),
                  b.StepFactors(t)[i].z.Vector());
      }
    }
  }
}

TEST(Nav2dTest, PresetsCarryTheGeneratingSigmas) {
  const Nav2dOptions d1 = Nav2dOptions::Preset("d1");
  EXPECT_EQ(d1.preset, "d1");
  EXPECT_EQ(d1.odom_sigmas, Vector3(0.1, 0.1, 0.1));
  EXPECT_EQ(d1.gps_sigmas, Vector3(1.0, 1.0, 0.1));
  const Nav2dOptions d2 = Nav2dOptions::Preset("d2");
  EXPECT_EQ(d2.preset, "d2");
  EXPECT_EQ(d2.odom_sigmas, Vector3(1.0, 2.0, 0.1));
  EXPECT_EQ(d2.gps_sigmas, Vector3(2.0, 1.0, 0.1));
  // The defaults are d1.
  const Nav2dOptions defaults;
  EXPECT_EQ(defaults.preset, "d1");
  EXPECT_EQ(defaults.odom_sigmas, d1.odom_sigmas);
  EXPECT_EQ(defaults.gps_sigmas, d1.gps_sigmas);
  EXPECT_EQ(Nav2dOptions::PresetNames(),
            (std::vector<std::string>{"d1", "d2"}));

  const Dataset dataset = GenerateNav2d(Options("d2", 2, 30, 9));
  EXPECT_EQ(dataset.preset, "d2");
  EXPECT_EQ(dataset.seed, 9u);
  EXPECT_EQ(dataset.generating_model.Get(FactorType::kOdom).sigmas(),
            d2.odom_sigmas);
  EXPECT_EQ(dataset.generating_model.Get(FactorType::kGps).sigmas(),
            d2.gps_sigmas);
  for (FactorType type :
       {FactorType::kBetween, FactorType::kGpsXy, FactorType::kPrior}) {
    EXPECT_FALSE(dataset.generating_model.Has(type));
  }
  for (const Trajectory& trajectory : dataset.trajectories) {
    for (const Factor& f : trajectory.factors()) {
      EXPECT_EQ(f.noise.sigmas(),
                f.type == FactorType::kOdom ? d2.odom_sigmas : d2.gps_sigmas);
    }
  }
}

TEST(Nav2dTest, UnknownPresetNamesTheKnownOnes) {
  try {
    Nav2dOptions::Preset("d3");
    FAIL() << "no exception";
  } catch (const InvalidArgumentError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("'d3'"), std::string::npos) << message;
    EXPECT_NE(message.find("d1, d2"), std::string::npos) << message;
  }
}

TEST(Nav2dTest, StreamHasGpsThenOdomAndGpsPerStep) {
  const Dataset dataset = GenerateNav2d(Options("d1", 3, 40, 4));
  ASSERT_EQ(dataset.trajectories.size(), 3u);
  EXPECT_EQ(dataset.trajectories[0].name, "traj-000");
  EXPECT_EQ(dataset.trajectories[1].name, "traj-001");
  EXPECT_EQ(dataset.trajectories[2].name, "traj-002");
  for (const Trajectory& trajectory : dataset.trajectories) {
    ASSERT_EQ(trajectory.num_steps(), 40u);
    ASSERT_TRUE(trajectory.has_ground_truth());
    EXPECT_EQ(trajectory.num_factors(), 2u * 40u - 1u);
    const auto first = trajectory.StepFactors(0);
    ASSERT_EQ(first.size(), 1u);
    EXPECT_EQ(first[0].type, FactorType::kGps);
    EXPECT_EQ(first[0].keys[0], 0u);
    for (std::size_t t = 1; t < trajectory.num_steps(); ++t) {
      const auto step = trajectory.StepFactors(t);
      ASSERT_EQ(step.size(), 2u) << t;
      EXPECT_EQ(step[0].type, FactorType::kOdom);
      EXPECT_EQ(step[0].keys[0], t - 1);
      EXPECT_EQ(step[0].keys[1], t);
      EXPECT_EQ(step[1].type, FactorType::kGps);
      EXPECT_EQ(step[1].keys[0], t);
    }
  }
}

TEST(Nav2dTest, SingleStepHasOnlyItsGps) {
  const Dataset dataset = GenerateNav2d(Options("d1", 1, 1, 0));
  const Trajectory& trajectory = dataset.trajectories[0];
  ASSERT_EQ(trajectory.num_steps(), 1u);
  ASSERT_EQ(trajectory.num_factors(), 1u);
  EXPECT_EQ(trajectory.factors()[0].type, FactorType::kGps);
  EXPECT_EQ(trajectory.ground_truth.size(), 1u);
}

TEST(Nav2dTest, LongPathsStayInTheRegion) {
  double min_x = kNav2dXMax, max_x = kNav2dXMin;
  double min_y = kNav2dYMax, max_y = kNav2dYMin;
  double min_margin = kNav2dYMax;
  for (std::uint64_t seed : {0u, 1u, 2u, 3u}) {
    const Dataset dataset = GenerateNav2d(Options("d1", 5, 2000, seed));
    for (const Trajectory& trajectory : dataset.trajectories) {
      const SE2& start = trajectory.ground_truth.front();
      // Starts keep a margin from the border.
      EXPECT_GT(start.x(), kNav2dXMin + 10.0);
      EXPECT_LT(start.x(), kNav2dXMax - 10.0);
      EXPECT_GT(start.y(), kNav2dYMin + 10.0);
      EXPECT_LT(start.y(), kNav2dYMax - 10.0);
      for (std::size_t t = 0; t < trajectory.ground_truth.size(); ++t) {
        const SE2& pose = trajectory.ground_truth[t];
        ASSERT_GE(pose.x(), kNav2dXMin) << trajectory.name << " t=" << t;
        ASSERT_LE(pose.x(), kNav2dXMax) << trajectory.name << " t=" << t;
        ASSERT_GE(pose.y(), kNav2dYMin) << trajectory.name << " t=" << t;
        ASSERT_LE(pose.y(), kNav2dYMax) << trajectory.name << " t=" << t;
        min_x = std::min(min_x, pose.x());
        max_x = std::max(max_x, pose.x());
        min_y = std::min(min_y, pose.y());
        max_y = std::max(max_y, pose.y());
        min_margin =
            std::min({min_margin, pose.x() - kNav2dXMin, kNav2dXMax - pose.x(),
                      pose.y() - kNav2dYMin, kNav2dYMax - pose.y()});
      }
    }
  }
  // With room to spare (the steering keeps ~2 m; see nav2d.cpp) ...
  EXPECT_GT(min_margin, 1.0);
  // ... and they use the region, not a corner of it.
  EXPECT_LT(min_x, -40.0);
  EXPECT_GT(max_x, 40.0);
  EXPECT_LT(min_y, 10.0);
  EXPECT_GT(max_y, 40.0);
}

TEST(Nav2dTest, EachStepIsOneMeterForwardThenABoundedTurn) {
  const Dataset dataset = GenerateNav2d(Options("d1", 3, 1000, 21));
  double max_turn = 0.0;
  for (const Trajectory& trajectory : dataset.trajectories) {
    const std::vector<SE2>& gt = trajectory.ground_truth;
    for (std::size_t t = 0; t + 1 < gt.size(); ++t) {
      const SE2 motion = gt[t].Between(gt[t + 1]);
      // Headings follow the path: the motion is straight ahead, 1 m.
      ASSERT_NEAR(motion.x(), kNav2dStepLength, 1e-9) << t;
      ASSERT_NEAR(motion.y(), 0.0, 1e-9) << t;
      ASSERT_NEAR((gt[t + 1].translation() - gt[t].translation()).norm(), 1.0,
                  1e-9);
      ASSERT_LE(std::abs(motion.theta()), kNav2dMaxTurnRate + 1e-12) << t;
      max_turn = std::max(max_turn, std::abs(motion.theta()));
    }
  }
  // The paths do turn.
  EXPECT_GT(max_turn, 0.1);
}

// The sample standard deviation of n ~ N(0, σ²) over N samples has relative
// standard error 1/sqrt(2N): 0.71% for N = 10⁴ (odometry, 5 × 2000 steps).
// Allow 5% (7 standard errors); the sample mean must lie within 5 σ/sqrt(N).
// The seed is fixed, so the tolerances guard against bugs, not bad luck.
void ExpectNoiseMatches(const std::vector<Vector3>& noise,
                        const Vector3& sigmas, const char* what) {
  const double n = static_cast<double>(noise.size());
  Vector3 mean = Vector3::Zero();
  for (const Vector3& e : noise) mean += e;
  mean /= n;
  Vector3 variance = Vector3::Zero();
  double xy = 0.0;
  for (const Vector3& e : noise) {
    variance += (e - mean).cwiseAbs2();
    xy += (e.x() - mean.x()) * (e.y() - mean.y());
  }
  variance /= n - 1.0;
  for (int i = 0; i < 3; ++i) {
    const double sd = std::sqrt(variance[i]);
    EXPECT_NEAR(sd / sigmas[i], 1.0, 0.05) << what << " component " << i;
    EXPECT_LT(std::abs(mean[i]), 5.0 * sigmas[i] / std::sqrt(n))
        << what << " component " << i;
  }
  // Components are independent: correlation within 5/sqrt(N).
  const double correlation =
      xy / (n - 1.0) / std::sqrt(variance.x() * variance.y());
  EXPECT_LT(std::abs(correlation), 5.0 / std::sqrt(n)) << what;
}

TEST(Nav2dTest, NoiseMatchesTheGeneratingSigmas) {
  for (const char* preset : {"d1", "d2"}) {
    SCOPED_TRACE(preset);
    const Dataset dataset = GenerateNav2d(Options(preset, 5, 2000, 3));
    const Nav2dOptions sigmas = Nav2dOptions::Preset(preset);
    const std::vector<Vector3> odom = Noise(dataset, FactorType::kOdom);
    const std::vector<Vector3> gps = Noise(dataset, FactorType::kGps);
    ASSERT_EQ(odom.size(), 5u * 1999u);
    ASSERT_EQ(gps.size(), 5u * 2000u);
    ExpectNoiseMatches(odom, sigmas.odom_sigmas, "odom");
    ExpectNoiseMatches(gps, sigmas.gps_sigmas, "gps");
  }
}

TEST(Nav2dTest, OtherSigmasKeepTheGroundTruthPath) {
  const Dataset d1 = GenerateNav2d(Options("d1", 3, 500, 17));
  const Dataset d2 = GenerateNav2d(Options("d2", 3, 500, 17));
  Nav2dOptions custom = Options("d1", 3, 500, 17);
  custom.odom_sigmas = {0.5, 0.25, 0.02};
  custom.gps_sigmas = {3.0, 3.0, 0.3};
  const Dataset d3 = GenerateNav2d(custom);
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(SameGroundTruth(d1.trajectories[k], d2.trajectories[k]));
    EXPECT_TRUE(SameGroundTruth(d1.trajectories[k], d3.trajectories[k]));
  }
  // The noise stream is shared too: the standardized noise n/σ is the same.
  const std::vector<Vector3> n1 = Noise(d1, FactorType::kOdom);
  const std::vector<Vector3> n2 = Noise(d2, FactorType::kOdom);
  ASSERT_EQ(n1.size(), n2.size());
  const Vector3 s1 = Nav2dOptions::Preset("d1").odom_sigmas;
  const Vector3 s2 = Nav2dOptions::Preset("d2").odom_sigmas;
  for (std::size_t i = 0; i < n1.size(); ++i) {
    ASSERT_TRUE(n1[i].cwiseQuotient(s1).isApprox(n2[i].cwiseQuotient(s2), 1e-9))
        << i;
  }
}

TEST(Nav2dTest, ValidateAcceptsPresetsAndReportsEachProblem) {
  EXPECT_EQ(Nav2dOptions().Validate(), "");
  EXPECT_EQ(Nav2dOptions::Preset("d2").Validate(), "");

  auto problem = [](auto change) {
    Nav2dOptions options;
    change(options);
    return options.Validate();
  };
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  constexpr double inf = std::numeric_limits<double>::infinity();
  struct Case {
    std::string message;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {problem([](Nav2dOptions& o) { o.trajectories = 0; }),
       "trajectories must be >= 1, got 0"},
      {problem([](Nav2dOptions& o) { o.steps = 0; }), "steps"},
      {problem([](Nav2dOptions& o) { o.steps = -5; }), "got -5"},
      {problem([](Nav2dOptions& o) { o.odom_sigmas[1] = 0.0; }),
       "odom_sigmas[1] must be finite and > 0"},
      {problem([](Nav2dOptions& o) { o.odom_sigmas[2] = -0.1; }),
       "odom_sigmas[2]"},
      {problem([](Nav2dOptions& o) { o.gps_sigmas[0] = nan; }),
       "gps_sigmas[0] must be finite and > 0"},
      {problem([](Nav2dOptions& o) { o.gps_sigmas[2] = inf; }),
       "gps_sigmas[2]"},
      {problem([](Nav2dOptions& o) { o.preset = "leo"; }),
       "unknown nav2d preset 'leo'; known presets: d1, d2"},
  };
  for (const Case& c : cases) {
    EXPECT_NE(c.message.find(c.expected), std::string::npos)
        << "'" << c.message << "' lacks '" << c.expected << "'";
  }
}

TEST(Nav2dTest, GenerateRejectsInvalidOptions) {
  Nav2dOptions options;
  options.steps = 0;
  try {
    GenerateNav2d(options);
    FAIL() << "no exception";
  } catch (const InvalidArgumentError& e) {
    EXPECT_NE(std::string(e.what()).find("steps"), std::string::npos)
        << e.what();
  }
  options = Nav2dOptions();
  options.gps_sigmas[1] = -1.0;
  EXPECT_THROW(GenerateNav2d(options), InvalidArgumentError);
}

}  // namespace
}  // namespace sigmad
