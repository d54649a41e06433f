#include "sigmad/data/city.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "sigmad/error.h"
#include "sigmad/graph/factor.h"
#include "sigmad/lie/se2.h"
#include "sigmad/solve/batch_solver.h"
#include "sigmad/solve/isam2.h"
#include "sigmad/solve/trajectory_replay.h"

namespace sigmad {
namespace {

constexpr double kHalfPi = std::numbers::pi / 2;

CityOptions Options(int trajectories, int steps, std::uint64_t seed) {
  CityOptions options;
  options.trajectories = trajectories;
  options.steps = steps;
  options.seed = seed;
  return options;
}

std::vector<const Factor*> OfType(const Trajectory& trajectory,
                                  FactorType type) {
  std::vector<const Factor*> out;
  for (const Factor& f : trajectory.factors()) {
    if (f.type == type) out.push_back(&f);
  }
  return out;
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

// The noise n of a relative measurement z = truth ∘ Exp(n) is
// −Log(z⁻¹ ∘ truth); the sign does not matter for the statistics.
Vector3 RelativeNoise(const Factor& f, const std::vector<SE2>& gt) {
  const SE2 truth = gt[f.keys[0]].Between(gt[f.keys[1]]);
  return f.z.Inverse().Compose(truth).Log();
}

// Checks that the sample mean of each component is within 4 standard errors
// of 0 and the sample standard deviation within `rel_tol` of the sigma.
void ExpectNoiseMatches(const std::vector<Vector3>& noise,
                        const Vector3& sigmas, double rel_tol) {
  ASSERT_GT(noise.size(), 1000u);
  const double n = static_cast<double>(noise.size());
  Vector3 mean = Vector3::Zero();
  for (const Vector3& e : noise) mean += e;
  mean /= n;
  Vector3 var = Vector3::Zero();
  for (const Vector3& e : noise) var += (e - mean).cwiseAbs2();
  var /= n - 1;
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(mean[i]), 4 * sigmas[i] / std::sqrt(n)) << i;
    EXPECT_NEAR(std::sqrt(var[i]) / sigmas[i], 1.0, rel_tol) << i;
  }
}

TEST(CityTest, DeterministicFromSeed) {
  const Dataset a = GenerateCity(Options(2, 600, 17));
  const Dataset b = GenerateCity(Options(2, 600, 17));
  ASSERT_EQ(a.trajectories.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    ExpectSameTrajectory(a.trajectories[k], b.trajectories[k]);
  }
  const Dataset c = GenerateCity(Options(2, 600, 18));
  EXPECT_NE(a.trajectories[0].ground_truth[0].Vector(),
            c.trajectories[0].ground_truth[0].Vector());
  EXPECT_NE(a.trajectories[0].factors()[1].z.Vector(),
            c.trajectories[0].factors()[1].z.Vector());
  EXPECT_NE(a.trajectories[0].factors()[1].z.Vector(),
            a.trajectories[1].factors()[1].z.Vector());
}

TEST(CityTest, ShorterRunsArePrefixesAndLoopDrawsAreNested) {
  const Dataset big = GenerateCity(Options(3, 1500, 4));
  const Dataset small = GenerateCity(Options(2, 700, 4));
  for (int k = 0; k < 2; ++k) {
    const Trajectory& b = big.trajectories[k];
    const Trajectory& s = small.trajectories[k];
    for (std::size_t t = 0; t < s.num_steps(); ++t) {
      ASSERT_EQ(s.ground_truth[t].Vector(), b.ground_truth[t].Vector());
      ASSERT_EQ(s.StepFactors(t).size(), b.StepFactors(t).size()) << t;
      for (std::size_t i = 0; i < s.StepFactors(t).size(); ++i) {
        ASSERT_EQ(s.StepFactors(t)[i].z.Vector(),
                  b.StepFactors(t)[i].z.Vector());
      }
    }
  }

  // The loop probability changes neither the path nor the odometry, and the
  // closures kept at 0.5 are some of those kept at 1, measured alike.
  CityOptions options = Options(1, 1500, 4);
  options.loop_probability = 0.0;
  const Trajectory none = GenerateCity(options).trajectories[0];
  options.loop_probability = 1.0;
  const Trajectory all = GenerateCity(options).trajectories[0];
  const Trajectory& half = big.trajectories[0];
  EXPECT_TRUE(OfType(none, FactorType::kBetween).empty());
  const std::vector<const Factor*> odom_none = OfType(none, FactorType::kOdom);
  const std::vector<const Factor*> odom_half = OfType(half, FactorType::kOdom);
  ASSERT_EQ(odom_none.size(), odom_half.size());
  for (std::size_t i = 0; i < odom_none.size(); ++i) {
    ASSERT_EQ(odom_none[i]->z.Vector(), odom_half[i]->z.Vector()) << i;
  }
  const std::vector<const Factor*> loops_all =
      OfType(all, FactorType::kBetween);
  const std::vector<const Factor*> loops_half =
      OfType(half, FactorType::kBetween);
  EXPECT_GT(loops_half.size(), 0u);
  EXPECT_LT(loops_half.size(), loops_all.size());
  std::size_t a = 0;
  for (const Factor* f : loops_half) {
    while (a < loops_all.size() && loops_all[a]->keys != f->keys) ++a;
    ASSERT_LT(a, loops_all.size()) << f->keys[0] << "-" << f->keys[1];
    EXPECT_EQ(loops_all[a]->z.Vector(), f->z.Vector());
  }
}

TEST(CityTest, PosesLieOnTheStreetsOfTheGrid) {
  struct Layout {
    int blocks;
    double block_length;
  };
  for (const Layout layout : {Layout{10, 10.0}, Layout{1, 1.0}, Layout{1, 4.0},
                              Layout{3, 1.0}, Layout{4, 7.0}}) {
    CityOptions options = Options(3, 800, 21);
    options.blocks = layout.blocks;
    options.block_length = layout.block_length;
    const double side = layout.blocks * layout.block_length;
    for (const Trajectory& trajectory : GenerateCity(options).trajectories) {
      for (std::size_t t = 0; t < trajectory.ground_truth.size(); ++t) {
        const SE2& pose = trajectory.ground_truth[t];
        SCOPED_TRACE("blocks " + std::to_string(layout.blocks) + " length " +
                     std::to_string(layout.block_length) + " step " +
                     std::to_string(t));
        const double quarter = std::round(pose.theta() / kHalfPi);
        EXPECT_NEAR(pose.theta(), quarter * kHalfPi, 1e-15);
        // The heading vector is exact (0 or ±1 components).
        EXPECT_EQ(std::abs(pose.rotation().c()) + std::abs(pose.rotation().s()),
                  1.0);
        EXPECT_EQ(pose.x(), std::round(pose.x()));
        EXPECT_EQ(pose.y(), std::round(pose.y()));
        EXPECT_GE(pose.x(), 0.0);
        EXPECT_LE(pose.x(), side);
        EXPECT_GE(pose.y(), 0.0);
        EXPECT_LE(pose.y(), side);
        const bool on_street =
            std::fmod(pose.x(), layout.block_length) == 0.0 ||
            std::fmod(pose.y(), layout.block_length) == 0.0;
        EXPECT_TRUE(on_street) << pose.x() << ", " << pose.y();
      }
    }
  }
}

TEST(CityTest, StepsAreOneMetreAndTurnOnlyAtIntersections) {
  CityOptions options = Options(2, 3000, 8);
  const double length = options.block_length;
  int straight = 0;
  int left = 0;
  int right = 0;
  for (const Trajectory& trajectory : GenerateCity(options).trajectories) {
    const std::vector<SE2>& gt = trajectory.ground_truth;
    // The first pose is at an intersection.
    EXPECT_EQ(std::fmod(gt[0].x(), length), 0.0);
    EXPECT_EQ(std::fmod(gt[0].y(), length), 0.0);
    for (std::size_t t = 1; t < gt.size(); ++t) {
      const SE2 motion = gt[t - 1].Between(gt[t]);
      // xₜ = xₜ₋₁ ∘ SE2(1, 0, ω), ω ∈ {0, ±π/2}.
      EXPECT_NEAR(motion.x(), kCityStepLength, 1e-12) << t;
      EXPECT_NEAR(motion.y(), 0.0, 1e-12) << t;
      const double omega = motion.theta();
      const bool at_intersection = std::fmod(gt[t].x(), length) == 0.0 &&
                                   std::fmod(gt[t].y(), length) == 0.0;
      if (std::abs(omega) < 1e-12) {
        if (at_intersection) ++straight;
      } else {
        EXPECT_TRUE(at_intersection) << t;
        EXPECT_NEAR(std::abs(omega), kHalfPi, 1e-12) << t;
        if (omega > 0) {
          ++left;
        } else {
          ++right;
        }
      }
    }
  }
  // Every choice is taken, in roughly equal shares (~600 intersections).
  EXPECT_GT(straight, 100);
  EXPECT_GT(left, 100);
  EXPECT_GT(right, 100);
}

// Step t's loop closure, if any, joins t to the most recent earlier pose at
// its position at least kCityMinLoopGap steps back; with probability 1
// every revisit has one.
TEST(CityTest, LoopClosuresJoinGenuinelyCoLocatedPoses) {
  for (const double p : {0.5, 1.0}) {
    CityOptions options = Options(2, 2000, 3);
    options.loop_probability = p;
    int revisits = 0;
    int closures = 0;
    for (const Trajectory& trajectory : GenerateCity(options).trajectories) {
      const std::vector<SE2>& gt = trajectory.ground_truth;
      for (std::size_t t = 0; t < trajectory.num_steps(); ++t) {
        // The revisit, found by brute force.
        int expected = -1;
        for (int j = static_cast<int>(t) - kCityMinLoopGap; j >= 0; --j) {
          if ((gt[j].translation() - gt[t].translation()).norm() <
              kCityLoopRadius) {
            expected = j;
            break;
          }
        }
        revisits += expected >= 0;
        int loops = 0;
        for (const Factor& f : trajectory.StepFactors(t)) {
          if (f.type != FactorType::kBetween) continue;
          ++loops;
          ++closures;
          EXPECT_EQ(f.keys[1], t);
          EXPECT_EQ(f.NewestKey(), t);
          EXPECT_EQ(static_cast<int>(f.keys[0]), expected) << t;
          EXPECT_LT((gt[f.keys[0]].translation() - gt[t].translation()).norm(),
                    kCityLoopRadius);
          EXPECT_GE(t - f.keys[0], static_cast<Key>(kCityMinLoopGap));
        }
        EXPECT_LE(loops, 1);
        if (p == 1.0) {
          EXPECT_EQ(loops, expected >= 0 ? 1 : 0) << t;
        }
      }
    }
    EXPECT_GT(revisits, 500);
    if (p == 1.0) {
      EXPECT_EQ(closures, revisits);
    } else {
      // Binomial(revisits, 0.5): 5 standard deviations either side.
      const double sd = std::sqrt(revisits * 0.25);
      EXPECT_NEAR(closures, 0.5 * revisits, 5 * sd);
    }
  }
}

TEST(CityTest, NoiseMatchesTheSigmas) {
  CityOptions options = Options(5, 2500, 12);
  options.odom_sigmas = Vector3(0.05, 0.1, 0.02);
  options.loop_sigmas = Vector3(0.2, 0.03, 0.05);
  options.loop_probability = 1.0;
  std::vector<Vector3> odom;
  std::vector<Vector3> loop;
  for (const Trajectory& trajectory : GenerateCity(options).trajectories) {
    for (const Factor& f : trajectory.factors()) {
      if (f.type == FactorType::kOdom) {
        odom.push_back(RelativeNoise(f, trajectory.ground_truth));
      } else if (f.type == FactorType::kBetween) {
        loop.push_back(RelativeNoise(f, trajectory.ground_truth));
      }
    }
  }
  // ~12500 odometry and several thousand loop samples: the relative standard
  // error of a sample standard deviation is 1/√(2N) < 1.5%, so 5% is more
  // than 3 of them.
  SCOPED_TRACE("odom");
  ExpectNoiseMatches(odom, options.odom_sigmas, 0.05);
  SCOPED_TRACE("loop");
  ExpectNoiseMatches(loop, options.loop_sigmas, 0.05);
}

TEST(CityTest, MetadataPriorAndNoiseModels) {
  CityOptions options = Options(3, 300, 6);
  options.odom_sigmas = Vector3(0.1, 0.2, 0.03);
  options.loop_sigmas = Vector3(0.4, 0.5, 0.06);
  const Dataset dataset = GenerateCity(options);
  EXPECT_EQ(dataset.preset, "city");
  EXPECT_EQ(dataset.seed, 6u);
  EXPECT_EQ(dataset.generating_model.Get(FactorType::kOdom).sigmas().head<3>(),
            options.odom_sigmas);
  EXPECT_EQ(
      dataset.generating_model.Get(FactorType::kBetween).sigmas().head<3>(),
      options.loop_sigmas);
  for (FactorType type :
       {FactorType::kGps, FactorType::kGpsXy, FactorType::kPrior}) {
    EXPECT_FALSE(dataset.generating_model.Has(type));
  }
  ASSERT_EQ(dataset.trajectories.size(), 3u);
  const char* names[] = {"city-000", "city-001", "city-002"};
  for (int k = 0; k < 3; ++k) {
    const Trajectory& trajectory = dataset.trajectories[k];
    EXPECT_EQ(trajectory.name, names[k]);
    EXPECT_TRUE(trajectory.has_ground_truth());
    ASSERT_EQ(trajectory.num_steps(), 300u);
    // Step 0: the prior on the true first pose; step t: odom(t−1, t) first.
    ASSERT_EQ(trajectory.StepFactors(0).size(), 1u);
    const Factor& prior = trajectory.StepFactors(0)[0];
    EXPECT_EQ(prior.type, FactorType::kPrior);
    EXPECT_EQ(prior.z.Vector(), trajectory.ground_truth[0].Vector());
    EXPECT_EQ(prior.noise.sigmas().head<3>(),
              Vector3::Constant(kCityPriorSigma));
    for (std::size_t t = 1; t < trajectory.num_steps(); ++t) {
      const auto step = trajectory.StepFactors(t);
      ASSERT_GE(step.size(), 1u);
      ASSERT_LE(step.size(), 2u);
      EXPECT_EQ(step[0].type, FactorType::kOdom);
      EXPECT_EQ(step[0].keys, (std::array<Key, 2>{t - 1, t}));
      EXPECT_EQ(step[0].noise.sigmas().head<3>(), options.odom_sigmas);
      if (step.size() == 2) {
        EXPECT_EQ(step[1].type, FactorType::kBetween);
        EXPECT_EQ(step[1].noise.sigmas().head<3>(), options.loop_sigmas);
      }
    }
  }
}

// The incremental smoother, one update per step as the robot would, ends
// where the batch optimum is: within 1% of its error (over 40 seeds of 1000
// and 3000 steps it was within 0.03%). The optimum itself is what the
// generating model predicts: the prior and the odometry form a spanning
// tree, so at the true sigmas 2·E is χ² with 3 degrees of freedom per loop
// closure.
TEST(CityTest, IncrementalSmootherReachesTheBatchOptimum) {
  const Dataset dataset = GenerateCity(Options(5, 1000, 2));
  double twice_optimum = 0.0;
  double dof = 0.0;
  for (const Trajectory& trajectory : dataset.trajectories) {
    SCOPED_TRACE(trajectory.name);
    const std::size_t loops = OfType(trajectory, FactorType::kBetween).size();
    ASSERT_GT(loops, 50u);
    const FactorGraph graph = trajectory.Graph();

    Values from_truth = trajectory.GroundTruthValues();
    const BatchSolverSummary truth = SolveBatch(graph, &from_truth);
    ASSERT_TRUE(truth.converged()) << truth.Report();
    Values from_odometry = trajectory.AbsoluteGuess();
    const BatchSolverSummary odometry = SolveBatch(graph, &from_odometry);
    ASSERT_TRUE(odometry.converged()) << odometry.Report();
    // Both starts find the same minimum.
    EXPECT_NEAR(odometry.final_error, truth.final_error,
                1e-6 * truth.final_error);
    const double optimum = std::min(truth.final_error, odometry.final_error);
    twice_optimum += 2 * optimum;
    dof += 3.0 * static_cast<double>(loops);

    Isam2 isam;
    ReplayResult result;
    ReplayTrajectory(trajectory, nullptr, &isam, &result);
    ASSERT_EQ(result.smoothed.size(), trajectory.num_steps());
    const double error = isam.Error();
    EXPECT_GE(error, optimum * (1 - 1e-9));
    EXPECT_LE(error, optimum * 1.01)
        << "iSAM2 " << error << ", batch " << optimum;
  }
  // χ²(dof) has mean dof and standard deviation √(2 dof); 5 of them.
  EXPECT_NEAR(twice_optimum, dof, 5 * std::sqrt(2 * dof));
}

TEST(CityTest, ValidateNamesTheProblem) {
  EXPECT_EQ(CityOptions().Validate(), "");
  struct Case {
    void (*mutate)(CityOptions&);
    const char* expected;
  };
  const Case cases[] = {
      {[](CityOptions& o) { o.trajectories = 0; }, "trajectories"},
      {[](CityOptions& o) { o.steps = 0; }, "steps"},
      {[](CityOptions& o) { o.blocks = 0; }, "blocks"},
      {[](CityOptions& o) { o.block_length = 0.5; }, "block_length"},
      {[](CityOptions& o) { o.block_length = 2.5; }, "whole number"},
      {[](CityOptions& o) { o.block_length = NAN; }, "block_length"},
      {[](CityOptions& o) { o.blocks = 200000; }, "side"},
      {[](CityOptions& o) { o.odom_sigmas[1] = 0.0; }, "odom_sigmas[1]"},
      {[](CityOptions& o) { o.loop_sigmas[2] = -1.0; }, "loop_sigmas[2]"},
      {[](CityOptions& o) { o.loop_sigmas[0] = INFINITY; }, "loop_sigmas[0]"},
      {[](CityOptions& o) { o.loop_probability = 1.5; }, "loop_probability"},
      {[](CityOptions& o) { o.loop_probability = NAN; }, "loop_probability"},
  };
  for (const Case& c : cases) {
    CityOptions options;
    c.mutate(options);
    const std::string problem = options.Validate();
    EXPECT_NE(problem.find(c.expected), std::string::npos)
        << c.expected << ": " << problem;
    try {
      GenerateCity(options);
      ADD_FAILURE() << "no exception for " << c.expected;
    } catch (const InvalidArgumentError& e) {
      EXPECT_NE(std::string(e.what()).find(problem), std::string::npos);
    }
  }
}

}  // namespace
}  // namespace sigmad
