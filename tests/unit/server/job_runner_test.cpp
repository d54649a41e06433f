// Jobs without sockets: a small nav2d problem on the job pool.
#include "job_runner.h"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "sigmad/data/nav2d.h"
#include "sigmad/error.h"
#include "sigmad/graph/feature.h"

namespace sigmad::server {
namespace {

using nlohmann::json;

class CollectingSink : public NotificationSink {
 public:
  void SendLine(std::string line) override {
    std::lock_guard<std::mutex> lock(mutex_);
    lines_.push_back(json::parse(line));
  }
  std::vector<json> lines() {
    std::lock_guard<std::mutex> lock(mutex_);
    return lines_;
  }

 private:
  std::mutex mutex_;
  std::vector<json> lines_;
};

JobSpec Spec(int iterations) {
  Nav2dOptions options = Nav2dOptions::Preset("d1");
  options.trajectories = 3;
  options.steps = 25;
  Dataset data = GenerateNav2d(options);
  JobSpec spec;
  spec.options.iterations = iterations;
  spec.train = {data.trajectories[0], data.trajectories[1]};
  spec.test = {data.trajectories[2]};
  return spec;
}

// Blocks until the job ends (at most 60 s).
bool AwaitDone(JobRunner& runner, const std::string& id) {
  std::mutex mutex;
  std::condition_variable cv;
  bool done = false;
  runner.WhenDone(id, [&] {
    std::lock_guard<std::mutex> lock(mutex);
    done = true;
    cv.notify_all();
  });
  std::unique_lock<std::mutex> lock(mutex);
  return cv.wait_for(lock, std::chrono::seconds(60), [&] { return done; });
}

TEST(JobRunnerTest, RunsAJobWithProgressAndResult) {
  JobRunner runner(1);
  auto sink = std::make_shared<CollectingSink>();
  const std::string id = runner.Start(Spec(3));
  EXPECT_EQ(id, "j-1");
  EXPECT_TRUE(runner.Subscribe(id, sink));
  ASSERT_TRUE(AwaitDone(runner, id));
  const json job = *runner.Get(id, true);
  EXPECT_EQ(job["state"], "succeeded") << job.dump();
  EXPECT_TRUE(job["result"].contains("test"));
  EXPECT_TRUE(job["history"].is_array());
  bool known = false;
  ASSERT_TRUE(runner.Model(id, &known));
  EXPECT_TRUE(known);
  EXPECT_EQ(runner.Counts().finished, 1u);
  // Progress (if it subscribed before the first iteration) and done.
  const std::vector<json> lines = sink->lines();
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines.back()["method"], "job.done");
  EXPECT_EQ(lines.back()["params"]["state"], "succeeded");
}

TEST(JobRunnerTest, RejectsBadSpecs) {
  JobRunner runner(1);
  JobSpec empty;
  EXPECT_THROW(runner.Start(empty), InvalidArgumentError);
  JobSpec no_gt = Spec(1);
  no_gt.train[0].ground_truth.clear();
  EXPECT_THROW(runner.Start(no_gt), InvalidArgumentError);
  JobSpec oracle = Spec(1);
  oracle.options.method = LearnMethod::kOracle;
  EXPECT_THROW(runner.Start(oracle), InvalidArgumentError);
  EXPECT_FALSE(runner.Get("j-1", false));
  bool known = true;
  EXPECT_FALSE(runner.Model("j-9", &known));
  EXPECT_FALSE(known);
}

// The message of the InvalidArgumentError runner.Start(spec) throws.
std::string StartError(JobRunner& runner, JobSpec spec) {
  try {
    runner.Start(std::move(spec));
  } catch (const InvalidArgumentError& e) {
    return e.what();
  }
  return "started";
}

TEST(JobRunnerTest, RefusesFeaturesTheSessionsDoNotCarry) {
  JobRunner runner(1);
  JobSpec weight = Spec(1);
  weight.options.learn = {"odom.sigma", "gps.sigma", "gps.x@hdop"};
  EXPECT_EQ(StartError(runner, weight),
            "params.learn: gps.x@hdop: the model reads feature hdop, but the "
            "gps factor on pose 0 carries no \"hdop\" (session \"" +
                weight.train[0].name + "\")");
  JobSpec init = Spec(1);
  ObservationModel model;
  model.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d(1, 1, 1)));
  model.Set(FactorType::kGps, DiagonalNoise(Eigen::Vector3d(1, 1, 1)));
  model.SetFeatureWeight(FactorType::kOdom, Quantity::kSigma, 2,
                         Feature::Parse("log_dt"), 0.5);
  init.init = model;
  EXPECT_EQ(StartError(runner, init),
            "params.init: the model reads feature log_dt, but the odom factor "
            "on pose 1 carries no \"dt\" (session \"" +
                init.train[0].name + "\")");
  JobSpec oracle = Spec(1);
  oracle.options.method = LearnMethod::kOracle;
  oracle.oracle = model;
  EXPECT_EQ(StartError(runner, oracle)
                .rfind("params.oracle: the model reads "
                       "feature log_dt",
                       0),
            0u);
  JobSpec bad_name = Spec(1);
  bad_name.options.learn = {"gps.x@HDOP"};
  EXPECT_EQ(
      StartError(runner, bad_name)
          .rfind("params.learn: gps.x@HDOP: feature name \"HDOP\" must start "
                 "with a letter a-z",
                 0),
      0u);
  JobSpec wrong_type = Spec(1);
  wrong_type.options.learn = {"gps.x@dist"};
  EXPECT_EQ(StartError(runner, wrong_type),
            "params.learn: feature dist is of relative motion (odom, between), "
            "not of gps");
  EXPECT_FALSE(runner.Get("j-1", false));
}

TEST(JobRunnerTest, CancelStopsARunningJobAndAQueuedOne) {
  JobRunner runner(1);
  JobSpec spec = Spec(1000000);
  spec.options.optimizer = Optimizer::kAdam;
  spec.options.learning_rate = 1e-4;
  const std::string running = runner.Start(spec);
  const std::string queued = runner.Start(Spec(3));
  // The second waits behind the first on the one job thread.
  EXPECT_EQ((*runner.Get(queued, false))["state"], "queued");
  EXPECT_EQ((*runner.Cancel(queued))["state"], "cancelled");
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  runner.Cancel(running);
  ASSERT_TRUE(AwaitDone(runner, running));
  EXPECT_EQ((*runner.Get(running, false))["state"], "cancelled");
  EXPECT_FALSE(runner.Cancel("j-77"));
}

TEST(JobRunnerTest, DroppedSubscribersAreSkipped) {
  JobRunner runner(1);
  const std::string id = runner.Start(Spec(2));
  {
    auto gone = std::make_shared<CollectingSink>();
    runner.Subscribe(id, gone);
  }
  auto kept = std::make_shared<CollectingSink>();
  runner.Subscribe(id, kept);
  ASSERT_TRUE(AwaitDone(runner, id));
  EXPECT_FALSE(kept->lines().empty());
}

}  // namespace
}  // namespace sigmad::server
