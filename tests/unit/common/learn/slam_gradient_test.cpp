// Learning with the landmarks unknown (SLAM): the replay maps them (each
// entering with its first reading), the closed-form MLE fits at their
// truth, and ift agrees with fd-central on a converged smoother whose
// graph holds 2D points beside the poses.
#include <gtest/gtest.h>

#include <cmath>

#include "../testing/converged_gradient.h"
#include "../testing/exact_smoother.h"
#include "../testing/slam_run.h"
#include "sigmad/error.h"
#include "sigmad/learn/gradient.h"
#include "sigmad/learn/leo.h"
#include "sigmad/learn/mle.h"
#include "sigmad/solve/trajectory_replay.h"

namespace sigmad {
namespace {

using testing::AsSlam;
using testing::BeaconRun;
using testing::BeaconRunTruth;

TEST(SlamLearning, ReplayMapsEveryLandmarkItSees) {
  const Trajectory t = AsSlam(BeaconRun(1, 60));
  ASSERT_GT(t.landmarks().size(), 2u);
  const ObservationModel model = BeaconRunTruth();
  Isam2 smoother;
  ReplayResult replay;
  ReplayTrajectory(t, &model, &smoother, &replay);
  ASSERT_EQ(replay.smoothed.size(), t.num_steps());
  ASSERT_EQ(replay.online.size(), t.num_steps());
  ASSERT_EQ(replay.landmarks.size(), t.landmarks().size());
  EXPECT_EQ(smoother.size(), t.num_steps() + t.landmarks().size());
  const LandmarkErrors mapped = CompareLandmarks(t, replay.landmarks);
  EXPECT_EQ(mapped.count, static_cast<int>(t.landmarks().size()));
  // Closer than each landmark's first reading places it.
  const Values guess = t.AbsoluteGuess();
  std::vector<Vector2> first;
  for (const TrajectoryLandmark& l : t.landmarks()) {
    first.push_back(guess.point2_at_slot(guess.Slot(l.key)));
  }
  EXPECT_LT(mapped.Rmse(), 0.8 * CompareLandmarks(t, first).Rmse());
  EXPECT_LT(mapped.Rmse(), 0.5);
  // The poses as well as with the surveyed landmarks, to within the map's
  // own uncertainty.
  EXPECT_LT(CompareTrajectories(replay.smoothed, t.ground_truth).rmse_t, 0.5);

  // Dead reckoning sees none: no landmark is compared.
  ThreadPool pool(1);
  Trajectory blind;
  for (const TrajectoryLandmark& l : t.landmarks()) blind.AddLandmark(l);
  blind.ground_truth = t.ground_truth;
  for (std::size_t k = 0; k < t.num_steps(); ++k) {
    std::vector<Factor> step;
    for (const Factor& f : t.StepFactors(k)) {
      if (t.LandmarkOf(f) < 0) step.push_back(f);
    }
    blind.AddStep(step);
  }
  const ModelEvaluation e =
      EvaluateModel(std::vector<Trajectory>{blind, t}, model, {}, pool);
  EXPECT_EQ(e.landmarks.count, mapped.count);
  EXPECT_NEAR(e.landmarks.Rmse(), mapped.Rmse(), 1e-12);
}

TEST(SlamLearning, AbsoluteGuessPlacesEachLandmarkFromItsFirstReading) {
  const Trajectory t = AsSlam(BeaconRun(3, 30));
  const Values guess = t.AbsoluteGuess();
  EXPECT_EQ(guess.size(), t.num_steps() + t.landmarks().size());
  const Values truth = t.GroundTruthValues();
  EXPECT_EQ(truth.size(), t.num_steps() + t.landmarks().size());
  for (const TrajectoryLandmark& l : t.landmarks()) {
    const Vector2 p = guess.point2_at_slot(guess.Slot(l.key));
    EXPECT_LT((p - *l.truth).norm(), 2.0) << l.key;
  }
}

TEST(SlamLearning, MleAtTheLandmarksTruthIsTheSurveyedOne) {
  // At the truth, a reading of a landmark variable has the error of the
  // same reading of the surveyed beacon: the fits are the same.
  const std::vector<Trajectory> known = {BeaconRun(1, 50), BeaconRun(2, 40)};
  const std::vector<Trajectory> slam = {AsSlam(known[0]), AsSlam(known[1])};
  const std::vector<std::string> learn = {"odom.sigma", "bearing_range.sigma",
                                          "bearing_range.bias"};
  const ModelParameters parameters(learn, BeaconRunTruth());
  const ObservationModel a = MaximumLikelihoodModel(known, parameters);
  const ObservationModel b = MaximumLikelihoodModel(slam, parameters);
  EXPECT_EQ(parameters.ToVector(a), parameters.ToVector(b));

  // A landmark without a truth: no fit at it.
  Trajectory unknown;
  unknown.ground_truth = slam[0].ground_truth;
  unknown.AddLandmark({testing::kSlamLandmarkKey0 + 1, std::nullopt});
  for (const TrajectoryLandmark& l : slam[0].landmarks()) {
    if (l.key != testing::kSlamLandmarkKey0 + 1) unknown.AddLandmark(l);
  }
  for (std::size_t k = 0; k < slam[0].num_steps(); ++k) {
    unknown.AddStep(slam[0].StepFactors(k));
  }
  EXPECT_THROW(
      MaximumLikelihoodModel(std::vector<Trajectory>{unknown}, parameters),
      InvalidArgumentError);
}

TEST(SlamLearning, IftAgreesWithFdCentralWithLandmarksAsUnknowns) {
  const std::vector<Trajectory> runs = {AsSlam(BeaconRun(1, 50)),
                                        AsSlam(BeaconRun(2, 40))};
  ObservationModel base;
  base.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d(0.08, 0.02, 0.03)));
  base.Set(FactorType::kBearingRange,
           DiagonalNoise(Eigen::Vector2d(0.05, 0.2)));
  base.SetBias(FactorType::kBearingRange, -0.01, 0);
  base.SetBias(FactorType::kBearingRange, 0.1, 1);
  for (RobustKind kernel : {RobustKind::kNone, RobustKind::kCauchy}) {
    SCOPED_TRACE(RobustKindName(kernel));
    ObservationModel m = base;
    if (kernel != RobustKind::kNone) {
      m.SetRobust(FactorType::kBearingRange, RobustKernel::Make(kernel, 1.5));
    }
    LearningProblem problem(
        runs,
        ModelParameters(
            {"odom.sigma", "bearing_range.sigma", "bearing_range.bias"}, m));
    problem.smoother = testing::ExactSmoother();
    const Eigen::VectorXd central = testing::ExpectIftMatchesFdCentral(
        problem, problem.parameters.ToVector(m));
    for (int k = 0; k < problem.parameters.size(); ++k) {
      EXPECT_NE(central[k], 0.0) << problem.parameters.Name(k);
    }
  }
}

TEST(SlamLearning, LeoRunsOverLandmarks) {
  const std::vector<Trajectory> runs = {AsSlam(BeaconRun(4, 30))};
  const ObservationModel m = BeaconRunTruth();
  LearningProblem problem(
      runs, ModelParameters({"odom.sigma", "bearing_range.sigma"}, m));
  ThreadPool pool(1);
  LearningWorkspace workspace(problem.smoother, pool.workers());
  const Eigen::VectorXd sigma = problem.parameters.ToVector(m);
  const LeoGradient g = ComputeLeoGradient(
      problem, sigma.cwiseProduct(sigma).cwiseInverse(), {}, pool, workspace);
  EXPECT_TRUE(g.gradient.allFinite());
  EXPECT_TRUE(std::isfinite(g.loss));
}

}  // namespace
}  // namespace sigmad
