#include "sigmad/learn/trainer.h"

#include <gtest/gtest.h>

#include "sigmad/data/nav2d.h"
#include "sigmad/error.h"
#include "sigmad/learn/mle.h"

namespace sigmad {
namespace {

// One pose at the origin heading 0, seen by a prior at (−1, −2) with σ = 1
// and by a gps_xy at z = (2, 4) whose two sigmas are learned. The estimate
// of each axis is the precision-weighted mean, which equals the truth (0, 0)
// when σ_a² = (z_a − 0)/(0 − p_a) · σ_p²: σ* = (√2, √2).
Trajectory TwoParameterProblem() {
  Trajectory t;
  t.name = "toy";
  t.ground_truth = {SE2(0, 0, 0)};
  const std::vector<Factor> step = {
      Factor::Prior(0, SE2(-1, -2, 0), DiagonalNoise::Isotropic(3, 1.0)),
      Factor::GpsXy(0, Vector2(2, 4), DiagonalNoise::Isotropic(2, 1.0))};
  t.AddStep(step);
  return t;
}

class KnownOptimum : public ::testing::TestWithParam<LearnMethod> {};

TEST_P(KnownOptimum, TwoParameterProblemConvergesToIt) {
  const std::vector<Trajectory> train = {TwoParameterProblem()};
  ThreadPool pool(1);
  for (Optimizer optimizer :
       {Optimizer::kLevenbergMarquardt, Optimizer::kAdam}) {
    TrainerOptions options;
    options.method = GetParam();
    options.optimizer = optimizer;
    options.iterations = optimizer == Optimizer::kAdam ? 2000 : 100;
    options.learning_rate = 0.02;
    Trainer trainer(options, pool);
    ObservationModel initial;
    initial.Set(FactorType::kGpsXy, DiagonalNoise::Isotropic(2, 0.5));
    const TrainerSummary s = trainer.Train(train, initial);
    const Eigen::VectorXd sigma =
        s.learned.Get(FactorType::kGpsXy).SigmasVector();
    EXPECT_NEAR(sigma[0], std::sqrt(2.0), 1e-3) << OptimizerName(optimizer);
    EXPECT_NEAR(sigma[1], std::sqrt(2.0), 1e-3) << OptimizerName(optimizer);
    EXPECT_LT(s.history.back().loss, 1e-6);
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, KnownOptimum,
                         ::testing::Values(LearnMethod::kFd, LearnMethod::kIft),
                         [](const auto& info) {
                           return info.param == LearnMethod::kFd ? "fd" : "ift";
                         });

Dataset Nav2d(const char* preset, int n, int steps, std::uint64_t seed) {
  Nav2dOptions o = Nav2dOptions::Preset(preset);
  o.trajectories = n;
  o.steps = steps;
  o.seed = seed;
  return GenerateNav2d(o);
}

ObservationModel AllOnes() {
  ObservationModel m;
  m.Set(FactorType::kOdom, DiagonalNoise::Isotropic(3, 1.0));
  m.Set(FactorType::kGps, DiagonalNoise::Isotropic(3, 1.0));
  return m;
}

TEST(Trainer, LevenbergMarquardtLowersTheLossEveryIteration) {
  const Dataset d = Nav2d("d2", 3, 60, 1);
  ThreadPool pool(2);
  TrainerOptions options;
  options.iterations = 8;
  Trainer trainer(options, pool);
  const TrainerSummary s = trainer.Train(d.trajectories, AllOnes());
  ASSERT_GE(s.history.size(), 2u);
  for (std::size_t i = 1; i < s.history.size(); ++i) {
    EXPECT_LT(s.history[i].loss, s.history[i - 1].loss) << i;
  }
  EXPECT_LT(s.history.back().train.rmse_r, s.history.front().train.rmse_r);
  EXPECT_GT(s.median_iteration_s, 0.0);
}

TEST(Trainer, ProgressCanStopAndCancelStops) {
  const Dataset d = Nav2d("d1", 1, 30, 2);
  ThreadPool pool(1);
  TrainerOptions options;
  options.optimizer = Optimizer::kAdam;
  options.iterations = 50;
  Trainer trainer(options, pool);
  int calls = 0;
  const TrainerSummary stopped = trainer.Train(
      d.trajectories, AllOnes(), nullptr, [&](const IterationRecord& r) {
        ++calls;
        EXPECT_EQ(r.iteration, calls - 1);
        return calls < 3;
      });
  EXPECT_EQ(calls, 3);
  EXPECT_EQ(stopped.iterations, 3);
  std::atomic<bool> cancel{true};
  const TrainerSummary cancelled =
      trainer.Train(d.trajectories, AllOnes(), nullptr, {}, &cancel);
  EXPECT_TRUE(cancelled.cancelled);
  EXPECT_EQ(cancelled.iterations, 0);
}

TEST(Trainer, MleRecoversTheGeneratingSigmas) {
  const Dataset d = Nav2d("d2", 10, 300, 3);
  const ModelParameters params =
      ModelParameters::ForTrajectories(d.trajectories);
  const Eigen::VectorXd mle =
      params.ToVector(MaximumLikelihoodModel(d.trajectories, params));
  const Eigen::VectorXd truth = params.ToVector(d.generating_model);
  // 3000 samples per component: the RMS is within a few percent.
  for (int k = 0; k < params.size(); ++k) {
    EXPECT_NEAR(mle[k] / truth[k], 1.0, 0.05) << params.Name(k);
  }
  EXPECT_NEAR(
      MaximumLikelihoodScale(d.trajectories, d.generating_model, params), 1.0,
      0.03);
  // Scaling the model by c is undone by the scale.
  const ObservationModel doubled = params.ToModel(2.0 * truth);
  EXPECT_NEAR(
      MaximumLikelihoodScale(d.trajectories, doubled, params),
      0.5 * MaximumLikelihoodScale(d.trajectories, d.generating_model, params),
      1e-12);
}

TEST(Trainer, LeoMovesFromAllOnesTowardTheData) {
  const Dataset d = Nav2d("d1", 3, 60, 4);
  ThreadPool pool(2);
  TrainerOptions options;
  options.method = LearnMethod::kLeo;
  options.iterations = 30;
  Trainer trainer(options, pool);
  const TrainerSummary s = trainer.Train(d.trajectories, AllOnes());
  EXPECT_EQ(s.iterations, 30);
  EXPECT_LT(s.history.back().train.rmse_t, s.history.front().train.rmse_t);
}

TEST(Trainer, OracleAndMleRunNoIteration) {
  const Dataset d = Nav2d("d1", 2, 30, 5);
  ThreadPool pool(1);
  TrainerOptions options;
  options.method = LearnMethod::kOracle;
  Trainer oracle(options, pool);
  EXPECT_THROW(oracle.Train(d.trajectories, AllOnes()), InvalidArgumentError);
  const TrainerSummary s =
      oracle.Train(d.trajectories, AllOnes(), &d.generating_model);
  EXPECT_EQ(s.learned, d.generating_model);
  EXPECT_EQ(s.iterations, 0);
}

TEST(Trainer, RejectsBadOptions) {
  ThreadPool pool(1);
  TrainerOptions options;
  options.iterations = -1;
  EXPECT_THROW(Trainer(options, pool), InvalidArgumentError);
}

}  // namespace
}  // namespace sigmad
