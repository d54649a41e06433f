// The learner's sums over a TrajectoryExchange of two processes, simulated
// in one: the second "rank" runs first and leaves its records behind, then
// the first gathers them. Its loss, gradient and normal equations must equal
// one process's bit for bit.
#include "sigmad/learn/sharded_for.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sigmad/data/nav2d.h"
#include "sigmad/error.h"
#include "sigmad/learn/gradient.h"
#include "sigmad/learn/leo.h"
#include "sigmad/learn/trajectory_shards.h"

namespace sigmad {
namespace {

struct OtherRankDone {};

// Rank `rank` of two; the records of both ranks live in `store`.
class TwoRanks final : public TrajectoryExchange {
 public:
  TwoRanks(int rank, std::vector<TrajectoryRecord>* store)
      : rank_(rank), store_(store) {}
  int processes() const override { return 2; }
  std::vector<std::size_t> Share(
      std::span<const std::size_t> poses) const override {
    return ShareOf(ShardByPoses(poses, 2), rank_);
  }
  void Gather(std::span<const std::size_t> share,
              std::vector<TrajectoryRecord>& records,
              std::exception_ptr error) override {
    if (error) std::rethrow_exception(error);
    store_->resize(records.size());
    for (std::size_t j : share) (*store_)[j] = records[j];
    if (rank_ == 1) throw OtherRankDone{};  // rank 0 finishes the sum
    for (std::size_t j = 0; j < records.size(); ++j) {
      if (records[j].empty()) records[j] = (*store_)[j];
    }
  }

 private:
  int rank_;
  std::vector<TrajectoryRecord>* store_;
};

class ShardedSums : public ::testing::Test {
 protected:
  ShardedSums() : data_(Data()), problem_(data_.trajectories, Parameters()) {}

  static Dataset Data() {
    Nav2dOptions o = Nav2dOptions::Preset("d1");
    o.trajectories = 5;
    o.steps = 30;
    o.seed = 3;
    return GenerateNav2d(o);
  }
  ModelParameters Parameters() const {
    return ModelParameters::ForTrajectories(data_.trajectories);
  }
  Eigen::VectorXd Theta() const {
    Eigen::VectorXd theta(6);
    theta << 0.3, 0.2, 0.05, 0.7, 1.5, 0.2;
    return theta;
  }

  // `compute` on one process, then on two simulated ones.
  template <typename Compute>
  auto OneAndTwo(const Compute& compute) {
    const auto one = compute(problem_);
    std::vector<TrajectoryRecord> store;
    TwoRanks rank1(1, &store), rank0(0, &store);
    LearningProblem shared = problem_;
    shared.exchange = &rank1;
    EXPECT_THROW(compute(shared), OtherRankDone);
    shared.exchange = &rank0;
    return std::make_pair(one, compute(shared));
  }

  Dataset data_;
  LearningProblem problem_;
  ThreadPool pool_{2};
};

TEST_F(ShardedSums, FdAndIftNormalEquationsAreBitIdentical) {
  for (GradientMethod method : {GradientMethod::kFd, GradientMethod::kIft}) {
    const auto [one, two] = OneAndTwo([&](const LearningProblem& p) {
      LearningWorkspace workspace(p.smoother, pool_.workers());
      GradientOptions options;
      options.method = method;
      options.want_jacobian = true;
      return ComputeGradient(p, Theta(), options, pool_, workspace);
    });
    EXPECT_EQ(one.loss, two.loss);
    EXPECT_EQ(one.gradient, two.gradient);
    EXPECT_EQ(one.jtj, two.jtj);
    EXPECT_EQ(one.jtr, two.jtr);
    EXPECT_EQ(one.smoothed.rmse_t, two.smoothed.rmse_t);
    EXPECT_EQ(one.online.rmse_r, two.online.rmse_r);
  }
}

TEST_F(ShardedSums, IftAdjointAndLossAreBitIdentical) {
  const auto [one, two] = OneAndTwo([&](const LearningProblem& p) {
    LearningWorkspace workspace(p.smoother, pool_.workers());
    GradientOptions options;
    options.method = GradientMethod::kIft;
    return ComputeGradient(p, Theta(), options, pool_, workspace);
  });
  EXPECT_EQ(one.gradient, two.gradient);
  const auto [loss1, loss2] = OneAndTwo([&](const LearningProblem& p) {
    LearningWorkspace workspace(p.smoother, pool_.workers());
    return EvaluateLoss(p, Theta(), pool_, workspace).loss;
  });
  EXPECT_EQ(loss1, loss2);
}

TEST_F(ShardedSums, LeoIsBitIdentical) {
  const auto [one, two] = OneAndTwo([&](const LearningProblem& p) {
    LearningWorkspace workspace(p.smoother, pool_.workers());
    return ComputeLeoGradient(p, Theta().cwiseAbs2().cwiseInverse(),
                              LeoOptions{}, pool_, workspace);
  });
  EXPECT_EQ(one.loss, two.loss);
  EXPECT_EQ(one.gradient, two.gradient);
}

// Every process owns everything here; what matters is that the failure
// goes to Gather (the collective that tells the others) before it is
// thrown.
class Witness final : public TrajectoryExchange {
 public:
  int processes() const override { return 2; }
  std::vector<std::size_t> Share(
      std::span<const std::size_t> poses) const override {
    std::vector<std::size_t> all;
    for (std::size_t j = 0; j < poses.size(); ++j) all.push_back(j);
    return all;
  }
  void Gather(std::span<const std::size_t>, std::vector<TrajectoryRecord>&,
              std::exception_ptr error) override {
    ++gathers;
    failed = error != nullptr;
    if (error) std::rethrow_exception(error);
  }
  int gathers = 0;
  bool failed = false;
};

TEST_F(ShardedSums, AFailedTaskReachesTheGatherBeforeItIsThrown) {
  Witness witness;
  ShardedTasks tasks;
  tasks.run = [](std::size_t j, int, int) {
    if (j == 3) throw InvalidArgumentError("trajectory 3 is bad");
  };
  tasks.pack = [](std::size_t, RecordWriter& out) { out.Scalar(1.0); };
  tasks.unpack = [](std::size_t, RecordReader&) {};
  EXPECT_THROW(ShardedFor(&witness, data_.trajectories, pool_, tasks),
               InvalidArgumentError);
  EXPECT_EQ(witness.gathers, 1);
  EXPECT_TRUE(witness.failed);
}

TEST(RecordReader, ReadsBackEveryBitAndRejectsAShortRecord) {
  TrajectoryRecord record;
  RecordWriter out(&record);
  Eigen::MatrixXd m(2, 3);
  m << 1.0 / 3.0, -0.0, 1e-310, 4, 5, std::nextafter(1.0, 2.0);
  out.Matrix(m);
  out.Vector(Eigen::VectorXd::Constant(2, 0.1));
  RecordReader in(record);
  EXPECT_EQ(in.Matrix(), m);
  EXPECT_EQ(in.Vector(), Eigen::VectorXd::Constant(2, 0.1));
  EXPECT_THROW(in.Scalar(), Error);
}

}  // namespace
}  // namespace sigmad
