#include "sigmad/solve/isam2.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "../testing/data_dir.h"
#include "../testing/small_graphs.h"
#include "../testing/smoother_checks.h"
#include "sigmad/data/city.h"
#include "sigmad/data/nav2d.h"
#include "sigmad/data/pose_graph_io.h"
#include "sigmad/data/random.h"
#include "sigmad/error.h"
#include "sigmad/linear/normal_equations.h"
#include "sigmad/solve/batch_solver.h"
#include "sigmad/solve/trajectory_replay.h"

namespace sigmad {
namespace {

double MaxDifference(const Values& a, const Values& b) {
  double worst = 0.0;
  for (Key k : a.keys()) {
    worst = std::max(
        worst, a.At(k).LocalCoordinates(b.At(k)).lpNorm<Eigen::Infinity>());
  }
  return worst;
}

// Feeds a problem to the smoother one pose at a time, in key order, each
// factor at the step of its newest key, as a robot would: the guess of a
// pose is the previous estimate composed with odometry (the first pose's
// from `problem.initial`).
void FeedIncrementally(const testing::Problem& problem, Isam2* isam) {
  const std::vector<Key> keys = problem.initial.keys();
  SE2 previous;
  for (Key key : keys) {
    FactorGraph step;
    for (const Factor& f : problem.graph) {
      if (f.NewestKey() == key) step.Add(f);
    }
    Values value;
    value.Insert(key, key == keys.front()
                          ? problem.initial.At(key)
                          : PredictPose(step.factors(), key, &previous));
    isam->Update(step, value);
    previous = isam->Estimate(key);
  }
}

TEST(Isam2, ForcedFullRelinearizationReachesTheBatchOptimum) {
  for (const testing::Problem& p :
       {testing::GpsChain(120, 1), testing::NoisyLoop(60, 2)}) {
    Isam2 isam;
    FeedIncrementally(p, &isam);
    for (int i = 0; i < 6; ++i) isam.RelinearizeAll();
    const Values optimum = testing::BatchOptimum(p.graph, p.initial);
    EXPECT_LT(MaxDifference(isam.Estimate(), optimum), 1e-8);
  }
}

// A range-only robot: odometry, a prior on pose 0 and ranges to three
// beacons with a bias and outliers under a kernel; each range arrives two
// steps after its pose (late), and a heading fix arrives five steps late.
struct RangeProblem {
  std::vector<FactorGraph> steps;  // what arrives with pose t
  std::vector<SE2> dead_reckoning;
  FactorGraph all;
};

RangeProblem MakeRangeProblem(RobustKind kernel, int n) {
  Rng rng(17);
  const DiagonalNoise odom_noise(Eigen::Vector3d(0.05, 0.02, 0.03));
  const DiagonalNoise range_noise(Eigen::VectorXd::Constant(1, 0.3));
  const DiagonalNoise heading_noise(Eigen::VectorXd::Constant(1, 0.05));
  const std::array<Vector2, 3> beacons = {Vector2(-5, 10), Vector2(15, -2),
                                          Vector2(6, 20)};
  std::vector<SE2> truth = {SE2(0, 0, 0.3)};
  RangeProblem p;
  p.steps.resize(n);
  p.dead_reckoning = {truth[0]};
  p.steps[0].Add(Factor::Prior(0, truth[0], DiagonalNoise::Isotropic(3, 0.01)));
  for (int t = 1; t < n; ++t) {
    const SE2 motion(0.5, 0.0, 0.1 * std::sin(0.2 * t));
    truth.push_back(truth.back() * motion);
    const SE2 z = motion.Retract(
        {0.05 * rng.Normal(), 0.02 * rng.Normal(), 0.03 * rng.Normal()});
    Factor odom = Factor::Odom(t - 1, t, z, odom_noise);
    odom.scale = 1.01;
    p.steps[t].Add(odom);
    p.dead_reckoning.push_back(p.dead_reckoning.back() *
                               SE2(odom.scale * z.translation(), z.rotation()));
  }
  for (int t = 0; t < n; ++t) {
    for (int b = 0; b < 3; ++b) {
      const double outlier = (t * 3 + b) % 17 == 0 ? 6.0 : 0.0;
      Factor range =
          Factor::Range(t, b, beacons[b],
                        (truth[t].translation() - beacons[b]).norm() + 0.8 +
                            outlier + 0.3 * rng.Normal(),
                        range_noise);
      range.bias = 0.8;
      range.set_robust(RobustKernel::Make(kernel, 2.0));
      p.steps[std::min(n - 1, t + 2)].Add(range);
    }
    if (t % 10 == 5) {
      p.steps[std::min(n - 1, t + 5)].Add(Factor::Heading(
          t, truth[t].theta() + 0.05 * rng.Normal(), heading_noise));
    }
  }
  for (const FactorGraph& step : p.steps) {
    for (const Factor& f : step) p.all.Add(f);
  }
  return p;
}

TEST(Isam2, LateRangeFactorsUnderEveryKernelReachTheBatchOptimum) {
  for (RobustKind kernel : {RobustKind::kNone, RobustKind::kHuber,
                            RobustKind::kCauchy, RobustKind::kTukey}) {
    SCOPED_TRACE(std::string(RobustKindName(kernel)));
    const RangeProblem p = MakeRangeProblem(kernel, 60);
    Isam2 isam;
    Values initial;
    for (std::size_t t = 0; t < p.steps.size(); ++t) {
      Values value;
      value.Insert(t, p.dead_reckoning[t]);
      initial.Insert(t, p.dead_reckoning[t]);
      isam.Update(p.steps[t], value);
    }
    // Reweighted least squares converges linearly: enough steps for 1e-8.
    for (int i = 0; i < 40; ++i) isam.RelinearizeAll();
    // Batch LM minimizes the same robust cost: from dead reckoning where
    // the cost is convex; from the smoother's estimate under Cauchy and
    // Tukey, whose costs have several minima (the smoother's must be one).
    const bool convex =
        kernel == RobustKind::kNone || kernel == RobustKind::kHuber;
    const Values optimum =
        testing::BatchOptimum(p.all, convex ? initial : isam.Estimate());
    EXPECT_LT(MaxDifference(isam.Estimate(), optimum), 1e-8);
    EXPECT_NEAR(isam.Error(), p.all.Error(optimum), 1e-9);
  }
}

TEST(Isam2, DefaultOptionsStayNearTheBatchOptimumOnNav2d) {
  for (const char* preset : {"d1", "d2"}) {
    Nav2dOptions options = Nav2dOptions::Preset(preset);
    options.trajectories = 3;
    options.steps = 300;
    options.seed = 11;
    const Dataset dataset = GenerateNav2d(options);
    for (const Trajectory& t : dataset.trajectories) {
      Isam2 isam;
      ReplayResult replay;
      ReplayTrajectory(t, nullptr, &isam, &replay);
      const FactorGraph graph = t.Graph();
      const double batch =
          graph.Error(testing::BatchOptimum(graph, t.AbsoluteGuess()));
      EXPECT_LT(isam.Error(), 1.01 * batch) << preset << " " << t.name;
      EXPECT_GE(isam.Error(), batch * (1 - 1e-9));
    }
  }
}

TEST(Isam2, W100WithinATenthOfAPercentOfTheBatchOptimum) {
  const std::string path = testing::DataFile("w100.graph");
  PoseGraph pg = ReadPoseGraph(path);
  pg.graph.Add(
      Factor::Prior(0, pg.initial.At(0), DiagonalNoise::Isotropic(3, 1e-4)));
  testing::Problem p{pg.graph, pg.initial, pg.initial};
  Isam2 isam;
  FeedIncrementally(p, &isam);
  const double batch =
      pg.graph.Error(testing::BatchOptimum(pg.graph, pg.initial));
  EXPECT_NEAR(batch, 0.5689273821, 1e-6);
  EXPECT_LT(isam.Error(), batch * 1.001) << isam.Error();
}

TEST(Isam2, WildfireZeroEqualsFullBackSubstitution) {
  const testing::Problem p = testing::NoisyLoop(80, 3);
  Isam2Options options;
  options.wildfire_threshold = 0.0;
  Isam2 isam(options);
  FeedIncrementally(p, &isam);
  std::vector<double> full(isam.delta().size(), 0.0);
  isam.bayes_tree().BackSubstitute(isam.linearization_point(), &full);
  EXPECT_EQ(full, isam.delta());
}

TEST(Isam2, PartialBackSubstitutionStaysCloseToFull) {
  const testing::Problem p = testing::GpsChain(300, 4);
  Isam2 isam;
  FeedIncrementally(p, &isam);
  std::vector<double> full(isam.delta().size(), 0.0);
  isam.bayes_tree().BackSubstitute(isam.linearization_point(), &full);
  double worst = 0.0;
  for (std::size_t i = 0; i < full.size(); ++i) {
    worst = std::max(worst, std::abs(full[i] - isam.delta()[i]));
  }
  EXPECT_LT(worst, 0.01);
}

TEST(Isam2, MarginalCovarianceIsABlockOfTheInverseInformation) {
  for (const testing::Problem& p :
       {testing::GpsChain(40, 5), testing::NoisyLoop(30, 6)}) {
    Isam2 isam;
    FeedIncrementally(p, &isam);
    const Eigen::MatrixXd covariance =
        testing::DenseInformation(isam).inverse();
    for (Key key = 0; key < 30; ++key) {
      const std::size_t s = isam.Slot(key);
      const Matrix3 expected = covariance.block<3, 3>(3 * s, 3 * s);
      EXPECT_LT((Matrix3(isam.MarginalCovariance(key)) - expected).norm(),
                1e-9 * expected.norm())
          << key;
    }
  }
}

// All marginals in one top-down pass equal the per-pose path solves; the
// widest separator seen.
std::size_t ExpectAllMarginalsMatch(const Isam2& isam) {
  const BayesTree& tree = isam.bayes_tree();
  const Values& layout = isam.linearization_point();
  const std::vector<Eigen::MatrixXd> all = tree.MarginalCovariances(layout);
  EXPECT_EQ(all.size(), isam.size());
  std::size_t widest = 0;
  std::size_t checked = 0;
  for (std::uint32_t s = 0; s < all.size(); ++s) {
    if (!tree.clique(s).in_tree) {
      EXPECT_EQ(all[s], Eigen::MatrixXd::Zero(3, 3)) << s;
      continue;
    }
    ++checked;
    widest = std::max(widest, tree.clique(s).separator().size());
    const Eigen::MatrixXd expected = tree.MarginalCovariance(layout, s);
    EXPECT_LT((all[s] - expected).norm(), 1e-9 * expected.norm()) << s;
  }
  EXPECT_EQ(checked, isam.size());
  return widest;
}

TEST(Isam2, AllMarginalCovariancesMatchThePerPoseSolves) {
  for (const testing::Problem& p :
       {testing::GpsChain(60, 8), testing::NoisyLoop(40, 9)}) {
    Isam2 isam;
    FeedIncrementally(p, &isam);
    EXPECT_GE(ExpectAllMarginalsMatch(isam), 1u);
  }
  // A small city with many loop closures: separators of several poses.
  CityOptions options;
  options.steps = 400;
  options.blocks = 3;
  options.block_length = 5.0;
  options.loop_probability = 1.0;
  options.seed = 4;
  const Dataset city = GenerateCity(options);
  Isam2 isam;
  ReplayResult replay;
  ReplayTrajectory(city.trajectories[0], nullptr, &isam, &replay);
  EXPECT_GE(ExpectAllMarginalsMatch(isam), 3u);
}

TEST(Isam2, SolveInformationMatchesADenseSolve) {
  const testing::Problem p = testing::NoisyLoop(25, 7);
  Isam2 isam;
  FeedIncrementally(p, &isam);
  const Eigen::MatrixXd H = testing::DenseInformation(isam);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(H.rows(), -2.0, 3.0);
  std::vector<double> x(b.data(), b.data() + b.size());
  isam.bayes_tree().SolveInformation(isam.linearization_point(), &x);
  const Eigen::VectorXd expected = H.ldlt().solve(b);
  for (std::size_t s = 0; s < isam.size(); ++s) {
    EXPECT_LT((Eigen::Map<const Vector3>(x.data() + 3 * s) -
               expected.segment<3>(3 * s))
                  .norm(),
              1e-9 * expected.norm());
  }
}

TEST(Isam2, PosteriorSamplesHaveTheMarginalCovariance) {
  // 20,000 draws: the sample covariance of a pose's tangent matches the
  // marginal covariance within 5% (relative Frobenius norm; the standard
  // error of a sample covariance from n draws is about √(2/n) ≈ 1%).
  const testing::Problem p = testing::GpsChain(30, 8);
  Isam2 isam;
  FeedIncrementally(p, &isam);
  Rng rng(123);
  const Key key = 12;
  const SE2 mean = isam.Estimate(key);
  const Matrix3 sample = testing::SampleCovariance<3>(
      isam, rng, 20000,
      [&](const Values& draw) { return mean.LocalCoordinates(draw.At(key)); });
  const Matrix3 marginal = isam.MarginalCovariance(key);
  EXPECT_LT((sample - marginal).norm(), 0.05 * marginal.norm())
      << sample << "\n vs \n"
      << marginal;
}

TEST(Isam2, ResultsAreIdenticalRunToRun) {
  const testing::Problem p = testing::NoisyLoop(70, 9);
  Isam2 a, b;
  FeedIncrementally(p, &a);
  FeedIncrementally(p, &b);
  const Values ea = a.Estimate(), eb = b.Estimate();
  for (Key k : ea.keys()) {
    EXPECT_EQ(ea.At(k).Vector(), eb.At(k).Vector());
  }
  // And after Reset, the same smoother gives the same again.
  a.Reset();
  FeedIncrementally(p, &a);
  const Values ea2 = a.Estimate();
  for (Key k : ea.keys()) EXPECT_EQ(ea.At(k).Vector(), ea2.At(k).Vector());
}

// A smoother is a value: a copy taken mid-stream (its Bayes tree and
// linearization cache deep-copied) goes on exactly as the original, and the
// original is unaffected by what the copy is fed.
TEST(Isam2, ACopyContinuesExactlyAsTheOriginal) {
  const testing::Problem p = testing::NoisyLoop(90, 4);
  testing::Problem first;
  for (const Factor& f : p.graph) {
    if (f.NewestKey() < 45) first.graph.Add(f);
  }
  for (Key k = 0; k < 45; ++k) first.initial.Insert(k, p.initial.At(k));
  Isam2 original;
  FeedIncrementally(first, &original);
  Isam2 copy = original;
  const Values before = original.Estimate();
  Isam2 assigned;
  assigned = original;
  // Poses 45.. by hand (FeedIncrementally starts from the first key).
  const auto feed_rest = [&](Isam2* isam) {
    SE2 previous = isam->Estimate(44);
    for (Key key = 45; key < 90; ++key) {
      FactorGraph step;
      for (const Factor& f : p.graph) {
        if (f.NewestKey() == key) step.Add(f);
      }
      Values value;
      value.Insert(key, PredictPose(step.factors(), key, &previous));
      isam->Update(step, value);
      previous = isam->Estimate(key);
    }
  };
  feed_rest(&copy);
  const Values untouched = original.Estimate();
  ASSERT_EQ(untouched.size(), before.size());
  for (Key k : before.keys()) {
    EXPECT_EQ(before.At(k).Vector(), untouched.At(k).Vector());
  }
  feed_rest(&original);
  feed_rest(&assigned);
  const Values eo = original.Estimate();
  for (const Isam2* other : {&copy, &assigned}) {
    const Values e = other->Estimate();
    ASSERT_EQ(e.size(), eo.size());
    for (Key k : eo.keys()) EXPECT_EQ(eo.At(k).Vector(), e.At(k).Vector());
  }
}

TEST(Isam2, AnUnderconstrainedPoseRaisesAndChangesNothing) {
  const testing::Problem p = testing::GpsChain(10, 10);
  Isam2 isam;
  FeedIncrementally(p, &isam);
  const Values before = isam.Estimate();

  // Pose 10 seen only by a position fix: its heading is free.
  FactorGraph bad;
  bad.Add(
      Factor::GpsXy(10, Vector2(11, 0), DiagonalNoise(Eigen::Vector2d(1, 1))));
  Values guess;
  guess.Insert(10, SE2(11, 0, 0));
  try {
    isam.Update(bad, guess);
    FAIL() << "expected IndeterminateSystemError";
  } catch (const IndeterminateSystemError& e) {
    EXPECT_EQ(e.key(), 10u);
    EXPECT_NE(std::string(e.what()).find("pose 10"), std::string::npos);
  }
  EXPECT_EQ(isam.size(), before.size());
  EXPECT_EQ(isam.factors().size(), p.graph.size());
  EXPECT_LT(MaxDifference(isam.Estimate(), before), 1e-12);

  // The smoother keeps working: the same pose with odometry goes in.
  FactorGraph good;
  good.Add(Factor::Odom(9, 10, SE2(1, 0, 0), DiagonalNoise()));
  isam.Update(good, guess);
  EXPECT_EQ(isam.size(), before.size() + 1);
}

TEST(Isam2, UnknownKeysAndDuplicatePosesAreRejected) {
  Isam2 isam;
  Values v;
  v.Insert(0, SE2());
  FactorGraph g;
  g.Add(Factor::Prior(0, SE2(), DiagonalNoise()));
  isam.Update(g, v);
  FactorGraph dangling;
  dangling.Add(Factor::Odom(0, 5, SE2(), DiagonalNoise()));
  EXPECT_THROW(isam.Update(dangling, Values()), InvalidArgumentError);
  EXPECT_THROW(isam.Update(FactorGraph(), v), InvalidArgumentError);
  EXPECT_EQ(isam.size(), 1u);
  EXPECT_EQ(isam.factors().size(), 1u);
}

TEST(Isam2, DisconnectedPartsWithPriorsFormAForest) {
  Isam2 isam;
  const DiagonalNoise n(Eigen::Vector3d(0.1, 0.1, 0.05));
  for (Key base : {Key{0}, Key{100}}) {
    FactorGraph g;
    g.Add(Factor::Prior(base, SE2(base, 0, 0), n));
    Values v;
    v.Insert(base, SE2(base, 0, 0));
    isam.Update(g, v);
    for (Key k = base + 1; k < base + 5; ++k) {
      FactorGraph step;
      step.Add(Factor::Odom(k - 1, k, SE2(1, 0, 0), n));
      Values value;
      value.Insert(k, SE2(k, 0.1, 0));
      isam.Update(step, value);
    }
  }
  EXPECT_EQ(isam.bayes_tree().roots().size(), 2u);
  EXPECT_NEAR(isam.Estimate(104).x(), 104.0, 1e-9);
  // Connecting them merges the trees.
  FactorGraph link;
  link.Add(Factor::Between(4, 104, SE2(100, 0, 0), n));
  isam.Update(link, Values());
  EXPECT_EQ(isam.bayes_tree().roots().size(), 1u);
}

TEST(Isam2, RejectsBadOptions) {
  Isam2Options options;
  options.relinearize_skip = 0;
  EXPECT_FALSE(options.Validate().empty());
  EXPECT_THROW(Isam2{options}, InvalidArgumentError);
  options = Isam2Options();
  options.wildfire_threshold = -1;
  EXPECT_THROW(Isam2{options}, InvalidArgumentError);
}

}  // namespace
}  // namespace sigmad
