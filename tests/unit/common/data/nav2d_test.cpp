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
            (std::vector<std::string>{"d1", "d2", "h1"}));

  const Dataset dataset = GenerateNav2d(Options("d2", 2, 30, 9));
  EXPECT_EQ(dataset.preset, "d2");
  EXPECT_EQ(dataset.seed, 9u);
  EXPECT_EQ(dataset.generating_model.Get(FactorType::kOdom).sigmas().head<3>(),
            d2.odom_sigmas);
  EXPECT_EQ(dataset.generating_model.Get(FactorType::kGps).sigmas().head<3>(),
            d2.gps_sigmas);
  for (FactorType type :
       {FactorType::kBetween, FactorType::kGpsXy, FactorType::kPrior}) {
    EXPECT_FALSE(dataset.generating_model.Has(type));
  }
  for (const Trajectory& trajectory : dataset.trajectories) {
    for (const Factor& f : trajectory.factors()) {
      EXPECT_EQ(f.noise.sigmas().head<3>(),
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

// ------------------------------------------------------ misspecified data

// Numbers of GenerateNav2d(d2, 2 runs × 50 steps, seed 42) computed before
// the misspecification options existed: with them off, the generator must
// still produce these bit for bit.
TEST(Nav2dTest, DefaultsReproduceTheDataOfBeforeTheMisspecificationOptions) {
  const Dataset dataset = GenerateNav2d(Options("d2", 2, 50, 42));
  EXPECT_TRUE(dataset.misspecification.IsNone());
  struct Pinned {
    int trajectory;
    std::size_t factor;
    Vector3 z;
  };
  const std::vector<Pinned> pinned = {
      {0, 0, {-30.476984922675843, 31.780805850649969, -0.40488453536838931}},
      {0, 1, {2.3887908242341762, 3.2853261159433549, 0.05917116350179237}},
      {0, 2, {-24.798216670014277, 31.46550474251945, -0.52266416464839383}},
      {0, 97, {0.9133275281227482, 0.11192524884013547, 0.0052279679810198296}},
      {0, 98, {13.428753662076023, 29.46997514434678, 1.2672373071451426}},
      {1, 0, {7.8712817616462054, 25.715712537696099, 0.93501302089785643}},
      {1, 1, {1.3017968690705324, 3.4305603585579711, 0.10799063765719749}},
      {1, 2, {8.9886177588372647, 26.80566816183077, 1.0726592627849001}},
      {1, 97, {0.050548985603270591, 3.514791906929474, -0.17010828057648034}},
      {1, 98, {-1.4183076268989461, 24.187399937560688, -1.9146463998023693}},
  };
  for (const Pinned& p : pinned) {
    const Factor& f = dataset.trajectories[p.trajectory].factors()[p.factor];
    EXPECT_EQ(f.z.Vector(), p.z) << p.trajectory << " " << p.factor;
  }
  // Zeros of either sign are "off".
  Nav2dOptions zeros = Options("d2", 2, 50, 42);
  zeros.gps_correlation = -0.0;
  zeros.odom_scale_bias = -0.0;
  zeros.odom_heading_drift = -0.0;
  zeros.gps_outlier_dof = -0.0;
  const Dataset same = GenerateNav2d(zeros);
  for (int k = 0; k < 2; ++k) {
    ExpectSameTrajectory(dataset.trajectories[k], same.trajectories[k]);
  }
}

// Per trajectory, the gps noise n of each pose divided by the sigmas.
std::vector<std::vector<Vector3>> StandardGpsNoise(const Dataset& dataset,
                                                   const Vector3& sigmas) {
  std::vector<std::vector<Vector3>> runs;
  for (const Trajectory& trajectory : dataset.trajectories) {
    std::vector<Vector3>& run = runs.emplace_back();
    for (const Factor& f : trajectory.factors()) {
      if (f.type != FactorType::kGps) continue;
      // z = x ∘ Exp(n): n = Log(x⁻¹ ∘ z).
      const Vector3 n =
          trajectory.ground_truth[f.keys[0]].Inverse().Compose(f.z).Log();
      run.push_back(n.cwiseQuotient(sigmas));
    }
  }
  return runs;
}

struct Moments {
  double mean = 0.0;
  double sd = 0.0;
  double excess_kurtosis = 0.0;
  // Σ (uₜ − ū)(uₜ₊₁ − ū) / Σ (uₜ − ū)² within the runs.
  double lag1 = 0.0;
};

Moments ComponentMoments(const std::vector<std::vector<Vector3>>& runs,
                         int component) {
  double n = 0.0;
  double sum = 0.0;
  for (const auto& run : runs) {
    for (const Vector3& u : run) {
      sum += u[component];
      n += 1.0;
    }
  }
  Moments m;
  m.mean = sum / n;
  double m2 = 0.0;
  double m4 = 0.0;
  double lag = 0.0;
  for (const auto& run : runs) {
    for (std::size_t t = 0; t < run.size(); ++t) {
      const double d = run[t][component] - m.mean;
      m2 += d * d;
      m4 += d * d * d * d;
      if (t + 1 < run.size()) lag += d * (run[t + 1][component] - m.mean);
    }
  }
  m.sd = std::sqrt(m2 / (n - 1.0));
  m.excess_kurtosis = (m4 / n) / ((m2 / n) * (m2 / n)) - 3.0;
  m.lag1 = lag / m2;
  return m;
}

// AR(1) with coefficient ρ over N samples: the lag-1 sample autocorrelation
// has standard error sqrt((1−ρ²)/N), the sample standard deviation relative
// standard error sqrt((1+ρ²)/(1−ρ²)/(2N)). With N = 2·10⁴ (10 runs × 2000
// poses) and ρ ≤ 0.7 these are ≤ 0.0071 and ≤ 0.0086; allow 0.04 and 5%
// (over 5 standard errors). Unit Student-t innovations (ν = 10) keep both
// (the AR(1) sums them) up to a larger spread of the variance estimate
// (kurtosis 4 instead of 3), still within these tolerances.
TEST(Nav2dTest, GpsCorrelationMakesAr1NoiseWithTheGeneratingSigma) {
  struct Case {
    double rho;
    double dof;
  };
  for (const Case& c : {Case{0.7, 0.0}, Case{0.3, 0.0}, Case{0.5, 10.0}}) {
    SCOPED_TRACE(testing::Message() << "rho " << c.rho << " dof " << c.dof);
    Nav2dOptions options = Options("d2", 10, 2000, 8);
    options.gps_correlation = c.rho;
    options.gps_outlier_dof = c.dof;
    const Dataset dataset = GenerateNav2d(options);
    EXPECT_EQ(dataset.misspecification.gps_correlation, c.rho);
    const auto runs = StandardGpsNoise(dataset, options.gps_sigmas);
    for (int i = 0; i < 3; ++i) {
      const Moments m = ComponentMoments(runs, i);
      EXPECT_NEAR(m.lag1, c.rho, 0.04) << "component " << i;
      EXPECT_NEAR(m.sd, 1.0, 0.05) << "component " << i;
      // The mean of an AR(1) sample has standard error
      // sqrt((1+ρ)/(1−ρ)/N) ≤ 0.017 for ρ ≤ 0.7.
      EXPECT_LT(std::abs(m.mean), 0.1) << "component " << i;
    }
    // The same noise stream: the paths and, when the draws are normals,
    // the odometry and the first gps of each run are those of ρ = 0.
    const Dataset plain = GenerateNav2d(Options("d2", 10, 2000, 8));
    for (int k = 0; k < 10; ++k) {
      const Trajectory& a = dataset.trajectories[k];
      const Trajectory& b = plain.trajectories[k];
      ASSERT_TRUE(SameGroundTruth(a, b));
      if (c.dof != 0.0) continue;
      EXPECT_EQ(a.factors()[0].z.Vector(), b.factors()[0].z.Vector());
      for (std::size_t i = 0; i < a.num_factors(); ++i) {
        if (a.factors()[i].type != FactorType::kOdom) continue;
        ASSERT_EQ(a.factors()[i].z.Vector(), b.factors()[i].z.Vector()) << i;
      }
    }
  }
}

// z = m ∘ Exp(n) with m the true 1 m step scaled by (1 + b) and turned by d:
// z's x exceeds the true one by b on average and its heading change by d,
// up to the noise (σ = 0.1; the mean of N = 9995 has standard error 0.001,
// allowed 0.005); y is unbiased; the spread is still σ.
TEST(Nav2dTest, OdomScaleBiasAndHeadingDriftAreTheMeanOdometryError) {
  struct Case {
    double bias;
    double drift;
  };
  for (const Case& c : {Case{0.05, 0.0}, Case{0.0, -0.02}, Case{-0.1, 0.01}}) {
    SCOPED_TRACE(testing::Message()
                 << "bias " << c.bias << " drift " << c.drift);
    Nav2dOptions options = Options("d1", 5, 2000, 13);
    options.odom_scale_bias = c.bias;
    options.odom_heading_drift = c.drift;
    const Dataset dataset = GenerateNav2d(options);
    EXPECT_EQ(dataset.misspecification.odom_scale_bias, c.bias);
    EXPECT_EQ(dataset.misspecification.odom_heading_drift, c.drift);
    std::vector<Vector3> errors;
    for (const Trajectory& trajectory : dataset.trajectories) {
      const std::vector<SE2>& gt = trajectory.ground_truth;
      for (const Factor& f : trajectory.factors()) {
        if (f.type != FactorType::kOdom) continue;
        const SE2 truth = gt[f.keys[0]].Between(gt[f.keys[1]]);
        errors.emplace_back(f.z.x() - truth.x(), f.z.y() - truth.y(),
                            WrapAngle(f.z.theta() - truth.theta()));
      }
    }
    ASSERT_EQ(errors.size(), 5u * 1999u);
    const double n = static_cast<double>(errors.size());
    Vector3 mean = Vector3::Zero();
    for (const Vector3& e : errors) mean += e;
    mean /= n;
    Vector3 variance = Vector3::Zero();
    for (const Vector3& e : errors) variance += (e - mean).cwiseAbs2();
    variance /= n - 1.0;
    EXPECT_NEAR(mean.x(), c.bias, 0.005);
    EXPECT_NEAR(mean.y(), 0.0, 0.005);
    EXPECT_NEAR(mean.z(), c.drift, 0.005);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(std::sqrt(variance[i]) / options.odom_sigmas[i], 1.0, 0.05)
          << "component " << i;
    }
    // Odometry draws no extra numbers: the gps data is that of b = d = 0.
    const Dataset plain = GenerateNav2d(Options("d1", 5, 2000, 13));
    for (int k = 0; k < 5; ++k) {
      const Trajectory& a = dataset.trajectories[k];
      const Trajectory& b = plain.trajectories[k];
      for (std::size_t i = 0; i < a.num_factors(); ++i) {
        if (a.factors()[i].type != FactorType::kGps) continue;
        ASSERT_EQ(a.factors()[i].z.Vector(), b.factors()[i].z.Vector()) << i;
      }
    }
  }
}

// Unit-variance Student-t gps noise, N = 1.5·10⁵ draws per component (10
// runs × 5000 poses; x, y and θ pooled: 4.5·10⁵). ν = 10: excess kurtosis
// 6/(ν−4) = 1, and the sample excess kurtosis has standard error
// sqrt(720/N) (from the moments of t₁₀ up to the 8th): 0.07 per component,
// 0.04 pooled; a Gaussian's would be 0 ± 0.013 per component. Require
// > 0.5 per component and > 0.7 pooled (7 standard errors). The sample sd
// has relative standard error sqrt((κ−1)/(4N)) ≈ 0.0022 per component
// (κ = 4); allow 2%. ν = 6.5, not an integer (Gamma shape 3.25): the sd
// likewise (κ = 5.4, standard error 0.0027), and a kurtosis > 0.8 per
// component, > 1 pooled (population 2.4; the estimator has no finite
// variance for ν ≤ 8, so only a loose bound).
TEST(Nav2dTest, GpsOutliersAreStudentTWithTheGeneratingSigma) {
  struct Case {
    double dof;
    double min_excess_kurtosis;
  };
  for (const Case& c : {Case{10.0, 0.7}, Case{6.5, 1.0}}) {
    SCOPED_TRACE(testing::Message() << "dof " << c.dof);
    Nav2dOptions options = Options("d1", 10, 5000, 2);
    options.gps_outlier_dof = c.dof;
    const Dataset dataset = GenerateNav2d(options);
    EXPECT_EQ(dataset.misspecification.gps_outlier_dof, c.dof);
    const auto runs = StandardGpsNoise(dataset, options.gps_sigmas);
    std::vector<std::vector<Vector3>> pooled(1);
    for (const auto& run : runs) {
      for (const Vector3& u : run) {
        for (int i = 0; i < 3; ++i) pooled[0].emplace_back(u[i], 0.0, 0.0);
      }
    }
    for (int i = 0; i < 3; ++i) {
      const Moments m = ComponentMoments(runs, i);
      EXPECT_NEAR(m.sd, 1.0, 0.02) << "component " << i;
      EXPECT_LT(std::abs(m.mean), 0.02) << "component " << i;  // 7 s.e.
      EXPECT_GT(m.excess_kurtosis, c.min_excess_kurtosis - 0.2)
          << "component " << i;
      // Independent in time.
      EXPECT_LT(std::abs(m.lag1), 0.02) << "component " << i;
    }
    const Moments all = ComponentMoments(pooled, 0);
    EXPECT_NEAR(all.sd, 1.0, 0.01);
    EXPECT_GT(all.excess_kurtosis, c.min_excess_kurtosis);
    // The paths do not depend on the noise.
    const Dataset plain = GenerateNav2d(Options("d1", 10, 5000, 2));
    for (int k = 0; k < 10; ++k) {
      EXPECT_TRUE(
          SameGroundTruth(dataset.trajectories[k], plain.trajectories[k]));
    }
  }
  // The default gps noise has no excess kurtosis (0 ± 0.007 pooled).
  const auto runs = StandardGpsNoise(GenerateNav2d(Options("d1", 10, 5000, 2)),
                                     Nav2dOptions::Preset("d1").gps_sigmas);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(ComponentMoments(runs, i).excess_kurtosis), 0.1);
  }
}

TEST(Nav2dTest, MisspecifiedRunsAreDeterministicAndShorterOnesArePrefixes) {
  Nav2dOptions options = Options("d2", 3, 400, 31);
  options.gps_correlation = 0.9;
  options.odom_scale_bias = 0.02;
  options.odom_heading_drift = 0.003;
  options.gps_outlier_dof = 3.5;
  const Dataset big = GenerateNav2d(options);
  const Dataset again = GenerateNav2d(options);
  options.trajectories = 2;
  options.steps = 150;
  const Dataset small = GenerateNav2d(options);
  for (int k = 0; k < 3; ++k) {
    ExpectSameTrajectory(big.trajectories[k], again.trajectories[k]);
  }
  for (int k = 0; k < 2; ++k) {
    const Trajectory& b = big.trajectories[k];
    const Trajectory& s = small.trajectories[k];
    for (std::size_t i = 0; i < s.num_factors(); ++i) {
      ASSERT_EQ(s.factors()[i].z.Vector(), b.factors()[i].z.Vector()) << i;
    }
  }
  // The factors and the generating model keep the Gaussian sigmas.
  EXPECT_EQ(big.generating_model.Get(FactorType::kGps).sigmas().head<3>(),
            options.gps_sigmas);
  EXPECT_EQ(big.misspecification, options.Misspecification());
}

TEST(Nav2dTest, ValidateReportsEachMisspecificationProblem) {
  Nav2dOptions edge;
  edge.gps_correlation = 0.999;
  edge.odom_scale_bias = -0.499;
  edge.odom_heading_drift = -0.5;
  edge.gps_outlier_dof = 2.001;
  EXPECT_EQ(edge.Validate(), "");
  EXPECT_EQ(ValidateNav2dMisspecification(edge.Misspecification()), "");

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
      {problem([](Nav2dOptions& o) { o.gps_correlation = 1.0; }),
       "gps_correlation must be in [0, 1), got 1"},
      {problem([](Nav2dOptions& o) { o.gps_correlation = -0.1; }),
       "gps_correlation must be in [0, 1), got -0.1"},
      {problem([](Nav2dOptions& o) { o.gps_correlation = nan; }),
       "gps_correlation must be in [0, 1), got nan"},
      {problem([](Nav2dOptions& o) { o.odom_scale_bias = 0.5; }),
       "odom_scale_bias must be finite with |b| < 0.5, got 0.5"},
      {problem([](Nav2dOptions& o) { o.odom_scale_bias = -0.75; }),
       "odom_scale_bias must be finite with |b| < 0.5, got -0.75"},
      {problem([](Nav2dOptions& o) { o.odom_scale_bias = inf; }),
       "odom_scale_bias must be finite with |b| < 0.5, got inf"},
      {problem([](Nav2dOptions& o) { o.odom_heading_drift = -inf; }),
       "odom_heading_drift must be finite, got -inf"},
      {problem([](Nav2dOptions& o) { o.odom_heading_drift = nan; }),
       "odom_heading_drift must be finite, got nan"},
      {problem([](Nav2dOptions& o) { o.gps_outlier_dof = 2.0; }),
       "gps_outlier_dof must be 0 (Gaussian) or finite and > 2, got 2"},
      {problem([](Nav2dOptions& o) { o.gps_outlier_dof = 1.5; }), "got 1.5"},
      {problem([](Nav2dOptions& o) { o.gps_outlier_dof = -3.0; }), "got -3"},
      {problem([](Nav2dOptions& o) { o.gps_outlier_dof = inf; }), "got inf"},
      {problem([](Nav2dOptions& o) { o.gps_outlier_dof = nan; }), "got nan"},
  };
  for (const Case& c : cases) {
    EXPECT_NE(c.message.find(c.expected), std::string::npos)
        << "'" << c.message << "' lacks '" << c.expected << "'";
  }

  Nav2dOptions options;
  options.gps_outlier_dof = 1.0;
  try {
    GenerateNav2d(options);
    FAIL() << "no exception";
  } catch (const InvalidArgumentError& e) {
    EXPECT_NE(std::string(e.what()).find("nav2d: gps_outlier_dof"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace sigmad
