// iSAM2 on SE(3) poses (DESIGN.md §3a): the same smoother, its cliques six
// wide, with every factor type on SE(3) poses, checked against the batch
// optimum and dense linear algebra as the 2D smoother is.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "../testing/exact_smoother.h"
#include "../testing/pose3_graph.h"
#include "../testing/smoother_checks.h"
#include "sigmad/error.h"
#include "sigmad/linear/normal_equations.h"
#include "sigmad/solve/isam2.h"

namespace sigmad {
namespace {

// Feeds a problem pose by pose: each step adds pose t (its guess from
// `initial`) and the factors whose newest key is t.
void FeedByPose(const testing::Problem& p, Isam2* isam) {
  for (std::size_t t = 0; t < p.initial.size(); ++t) {
    const Key key = p.initial.keys()[t];
    std::vector<Factor> step;
    for (const Factor& f : p.graph) {
      if (f.NewestKey() == key) step.push_back(f);
    }
    Values values;
    values.Insert(key, p.initial.pose3_at_slot(t));
    isam->Update(step, values);
  }
}

TEST(Isam2Se3, ReachesTheBatchOptimum) {
  for (const double noise : {0.0, 1.0}) {
    const testing::Problem p = testing::Pose3Problem(60, noise, 3);
    Isam2 isam(testing::ExactSmoother());
    FeedByPose(p, &isam);
    for (int i = 0; i < 4; ++i) isam.RelinearizeAll();
    const Values estimate = isam.Estimate();
    ASSERT_EQ(estimate.size(), p.initial.size());
    const Values optimum = testing::BatchOptimum(p.graph, p.initial);
    EXPECT_LT(testing::MaxVariableDifference(estimate, optimum), 1e-8) << noise;
    if (noise == 0.0) {
      EXPECT_LT(testing::MaxVariableDifference(optimum, p.truth), 1e-8);
    }
  }
}

TEST(Isam2Se3, DefaultOptionsStayNearTheBatchOptimum) {
  const testing::Problem p = testing::Pose3Problem(100, 1.0, 5);
  Isam2 isam;
  FeedByPose(p, &isam);
  const double optimum =
      p.graph.Error(testing::BatchOptimum(p.graph, p.initial));
  EXPECT_LT(isam.Error(), optimum * 1.01) << isam.Error() << " vs " << optimum;
  EXPECT_GT(isam.Error(), optimum * (1 - 1e-9));
}

TEST(Isam2Se3, CliquesAreSixWide) {
  const testing::Problem p = testing::Pose3Problem(30, 1.0, 7);
  Isam2 isam;
  FeedByPose(p, &isam);
  for (std::uint32_t s = 0; s < isam.size(); ++s) {
    const Clique& c = isam.bayes_tree().clique(s);
    EXPECT_EQ(c.frontal_dim(), 6);
    EXPECT_EQ(c.separator_dim(),
              6 * static_cast<Eigen::Index>(c.separator().size()));
    EXPECT_FALSE(c.compact());
  }
}

TEST(Isam2Se3, MarginalsAreBlocksOfTheInverseInformation) {
  const testing::Problem p = testing::Pose3Problem(40, 1.0, 9);
  Isam2 isam;
  FeedByPose(p, &isam);
  const Values& theta = isam.linearization_point();
  const Eigen::MatrixXd covariance = testing::DenseInformation(isam).inverse();
  const std::vector<Eigen::MatrixXd> all =
      isam.bayes_tree().MarginalCovariances(theta);
  for (std::size_t s = 0; s < theta.size(); ++s) {
    const Eigen::Index o = static_cast<Eigen::Index>(theta.offset(s));
    const Eigen::MatrixXd expected = covariance.block(o, o, 6, 6);
    const Eigen::MatrixXd one = isam.MarginalCovariance(theta.keys()[s]);
    ASSERT_EQ(one.rows(), 6);
    EXPECT_LT((one - expected).norm(), 1e-9 * expected.norm()) << s;
    EXPECT_LT((all[s] - expected).norm(), 1e-9 * expected.norm()) << s;
  }
}

TEST(Isam2Se3, A2dFactorIsRefusedAndChangesNothing) {
  const testing::Problem p = testing::Pose3Problem(10, 1.0, 11);
  Isam2 isam;
  FeedByPose(p, &isam);
  const Values before = isam.Estimate();
  Values next;
  next.Insert(10, before.pose3_at_slot(9));
  const std::vector<Factor> odom = {
      Factor::Odom(9, 10, SE2(), DiagonalNoise())};
  EXPECT_THROW(isam.Update(odom, next), InvalidArgumentError);
  EXPECT_EQ(isam.size(), before.size());
  EXPECT_EQ(testing::MaxVariableDifference(isam.Estimate(), before), 0.0);
}

// The exact Hessian (ift's) on SE(3) poses: at exact measurements (every
// residual 0) the second-order terms vanish and it is Gauss-Newton's; with
// noisy ones its gradient is Gauss-Newton's Aᵀb and it differs.
TEST(Isam2Se3, TheExactHessianIsGaussNewtonsAtZeroResiduals) {
  for (double noise : {0.0, 1.0}) {
    const testing::Problem p = testing::Pose3Problem(25, noise, 13);
    NormalEquations exact(p.graph, p.truth);
    exact.AssembleExactHessian(p.graph, p.truth, 1e-6);
    NormalEquations gauss_newton(p.graph, p.truth);
    gauss_newton.Assemble(p.graph, p.truth);
    const Eigen::MatrixXd He(exact.hessian());
    const Eigen::MatrixXd Hg(gauss_newton.hessian());
    ASSERT_EQ(He.rows(), 6 * 25);
    const double gap = (He - Hg).norm() / Hg.norm();
    if (noise == 0.0) {
      EXPECT_LT(gap, 1e-7);
    } else {
      EXPECT_GT(gap, 1e-6);
      EXPECT_LT(gap, 0.2);
    }
    EXPECT_LT((exact.gradient() - gauss_newton.gradient()).norm(),
              1e-9 * (1.0 + gauss_newton.gradient().norm()));
  }
}

}  // namespace
}  // namespace sigmad
