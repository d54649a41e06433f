#include "sigmad/graph/bearing_range_factor.h"

#include <gtest/gtest.h>

#include <numbers>

#include "../testing/numerical_derivative.h"
#include "../testing/random_poses.h"
#include "sigmad/error.h"
#include "sigmad/graph/factor_linearization.h"

namespace sigmad {
namespace {

using testing::NumericJacobian;
using testing::NumericVectorJacobian;

TEST(BearingRange, ErrorIsBearingAndRangeInThePoseFrame) {
  // Facing +y from (1, 1): a point at (1, 3) is dead ahead at 2 m, one at
  // (0, 1) 90° to the left at 1 m.
  const SE2 x(1, 1, std::numbers::pi / 2);
  const Vector2 ahead = BearingRangeError({0.0, 2.0}, x, Vector2(1, 3));
  EXPECT_NEAR(ahead.norm(), 0.0, 1e-15);
  const Vector2 left = BearingRangeError({0.1, 0.5}, x, Vector2(0, 1));
  EXPECT_NEAR(left.x(), std::numbers::pi / 2 - 0.1, 1e-15);
  EXPECT_NEAR(left.y(), 0.5, 1e-15);
}

TEST(BearingRange, BearingErrorIsWrapped) {
  const SE2 x(0, 0, 0);
  // Bearing π − 0.01 measured as −π + 0.01: 0.02 apart, not 2π − 0.02.
  const Vector2 e =
      BearingRangeError({-std::numbers::pi + 0.01, 1.0}, x,
                        Vector2(std::cos(std::numbers::pi - 0.01),
                                std::sin(std::numbers::pi - 0.01)));
  EXPECT_NEAR(e.x(), -0.02, 1e-12);
}

TEST(BearingRange, JacobiansMatchCentralDifferences) {
  const std::vector<SE2> poses = testing::RandomPoses(30, 5);
  for (std::size_t k = 0; k + 1 < poses.size(); ++k) {
    const SE2& x = poses[k];
    const Vector2 p = poses[k + 1].translation() + Vector2(0.7, -0.4);
    const Vector2 z(0.3, 2.0);
    Matrix23 J_x;
    Matrix2 J_p;
    BearingRangeError(z, x, p, &J_x, &J_p);
    const Matrix23 numeric_x = NumericJacobian<2>(
        [&](const SE2& y) { return BearingRangeError(z, y, p); }, x);
    const Matrix2 numeric_p = NumericVectorJacobian<2, 2>(
        [&](const Vector2& q) { return BearingRangeError(z, x, q); }, p);
    EXPECT_TRUE(J_x.isApprox(numeric_x, 1e-7)) << k << "\n"
                                               << J_x << "\n"
                                               << numeric_x;
    EXPECT_TRUE(J_p.isApprox(numeric_p, 1e-7)) << k;
  }
}

TEST(BearingRange, NoDerivativeAtThePoseItself) {
  Matrix23 J_x;
  Matrix2 J_p;
  BearingRangeError({0, 0}, SE2(1, 2, 0.3), Vector2(1, 2), &J_x, &J_p);
  EXPECT_TRUE(J_x.isZero());
  EXPECT_TRUE(J_p.isZero());
}

// The pose-to-point linearization: 2 rows, whitened by the factor's two
// sigmas, its gradient Aᵀb that of the cost.
TEST(BearingRange, LinearizedToAPointWhitensAndMatchesTheCost) {
  const SE2 x(1, -2, 0.4);
  const Vector2 p(4, 1);
  Factor f = Factor::BearingRange(0, 1, 0.2, 3.0,
                                  DiagonalNoise(Eigen::Vector2d(0.05, 0.3)));
  for (bool robust : {false, true}) {
    if (robust) f.set_robust(RobustKernel{RobustKind::kHuber, 0.5});
    const WhitenedBlocks<2, 3, 2> w = LinearizeFactor(f, x, p);
    Values v;
    v.Insert(0, x);
    v.InsertPoint(1, p);
    EXPECT_NEAR(w.cost, FactorCost(f, v, 0, 1), 1e-15);
    const Eigen::Matrix<double, 2, 1> g = w.A1.transpose() * w.b;
    const Eigen::Matrix<double, 1, 2> numeric = NumericVectorJacobian<1, 2>(
        [&](const Vector2& q) {
          Values u = v;
          const Vector2 step = q - p;
          u.Retract(1, step.data());
          return Eigen::Matrix<double, 1, 1>(FactorCost(f, u, 0, 1));
        },
        p);
    EXPECT_TRUE(g.transpose().isApprox(numeric, 1e-6)) << robust;
  }
}

// To a surveyed landmark: a unary factor whose landmark position sits in
// the z it does not measure, 160 bytes like every factor.
TEST(BearingRangeToBeacon, IsUnaryAndKeepsTheLandmarkApart) {
  static_assert(sizeof(Factor) == 160);
  const Factor f = Factor::BearingRangeToBeacon(
      4, 7, Vector2(3, -1), 0.25, 6.5, DiagonalNoise::Isotropic(2, 0.1));
  EXPECT_EQ(f.type, FactorType::kBearingRange);
  EXPECT_EQ(f.arity(), 1);
  EXPECT_TRUE(f.ToBeacon());
  EXPECT_EQ(f.keys[0], 4u);
  EXPECT_EQ(f.keys[1], 4u);
  EXPECT_EQ(f.NewestKey(), 4u);
  EXPECT_EQ(f.beacon, 7);
  EXPECT_EQ(f.beacon_xy(), Vector2(3, -1));
  EXPECT_EQ(f.z_xy, Vector2(0.25, 6.5));
  const Factor to_pose =
      Factor::BearingRange(4, 9, 0.25, 6.5, DiagonalNoise::Isotropic(2, 0.1));
  EXPECT_EQ(to_pose.arity(), 2);
  EXPECT_FALSE(to_pose.ToBeacon());
  EXPECT_THROW(Factor::BearingRangeToBeacon(4, -1, Vector2(0, 0), 0, 1,
                                            DiagonalNoise::Isotropic(2, 0.1)),
               InvalidArgumentError);
  Factor range =
      Factor::Range(1, 2, Vector2(5, 6), 3.0, DiagonalNoise::Isotropic(1, 1));
  EXPECT_EQ(range.beacon_xy(), Vector2(5, 6));
  range.set_beacon_xy(Vector2(-1, 2));
  EXPECT_EQ(range.z_xy, Vector2(-1, 2));
}

// e = (wrap(b(d) + β_b − z_b), ‖d‖ + β_r − z_r), d the landmark in the
// pose's frame.
TEST(BearingRangeToBeacon, ErrorAddsBothBiasesToThePrediction) {
  const SE2 x(1, 1, std::numbers::pi / 2);
  Factor f = Factor::BearingRangeToBeacon(0, 3, Vector2(1, 3), 0.1, 2.5,
                                          DiagonalNoise::Isotropic(2, 1.0));
  Vector3 e = FactorError(f, x, nullptr);
  EXPECT_NEAR(e[0], -0.1, 1e-15);
  EXPECT_NEAR(e[1], -0.5, 1e-15);
  EXPECT_EQ(e[2], 0.0);
  f.bias = 0.04;
  f.set_bias_component(1, 0.3);
  EXPECT_EQ(f.bias_component(0), 0.04);
  EXPECT_EQ(f.bias_component(1), 0.3);
  e = FactorError(f, x, nullptr);
  EXPECT_NEAR(e[0], -0.06, 1e-15);
  EXPECT_NEAR(e[1], -0.2, 1e-15);
  // The same biases between two poses.
  Factor g = Factor::BearingRange(0, 1, 0.1, 2.5, f.noise);
  g.bias = 0.04;
  g.set_bias_component(1, 0.3);
  const SE2 other(1, 3, 0.7);
  const Vector3 eg = FactorError(g, x, &other);
  EXPECT_NEAR(eg[0], -0.06, 1e-15);
  EXPECT_NEAR(eg[1], -0.2, 1e-15);
}

TEST(BearingRangeToBeacon, JacobianMatchesCentralDifferences) {
  const std::vector<SE2> poses = testing::RandomPoses(30, 11);
  for (std::size_t k = 0; k + 1 < poses.size(); ++k) {
    Factor f = Factor::BearingRangeToBeacon(
        0, 2, poses[k + 1].translation() + Vector2(1.5, -0.5), 0.3, 2.0,
        DiagonalNoise(Eigen::Vector2d(0.05, 0.2)));
    f.bias = 0.02;
    f.set_bias_component(1, -0.1);
    const SE2& x = poses[k];
    Matrix3 J0;
    FactorError(f, x, nullptr, &J0);
    const Eigen::Matrix<double, 3, 3> numeric = NumericJacobian<3>(
        [&](const SE2& y) { return FactorError(f, y, nullptr); }, x);
    EXPECT_TRUE(J0.isApprox(numeric, 1e-7)) << k << "\n"
                                            << J0 << "\n"
                                            << numeric;
    EXPECT_TRUE(J0.row(2).isZero());
    // Whitened: the gradient Aᵀb is that of the cost.
    const WhitenedFactor w = LinearizeFactor(f, x, nullptr);
    const Eigen::Matrix<double, 1, 3> g = (w.A0.transpose() * w.b).transpose();
    const Eigen::Matrix<double, 1, 3> numeric_g = NumericJacobian<1>(
        [&](const SE2& y) {
          return Eigen::Matrix<double, 1, 1>(FactorCost(f, y, nullptr));
        },
        x);
    EXPECT_TRUE(g.isApprox(numeric_g, 1e-6)) << k;
  }
}

// Between two poses, with the biases: both Jacobians against central
// differences.
TEST(BearingRange, PoseToPoseJacobiansWithBiasesMatchCentralDifferences) {
  const std::vector<SE2> poses = testing::RandomPoses(20, 3);
  for (std::size_t k = 0; k + 1 < poses.size(); ++k) {
    Factor f =
        Factor::BearingRange(0, 1, -0.4, 3.0, DiagonalNoise::Isotropic(2, 0.1));
    f.bias = -0.03;
    f.set_bias_component(1, 0.2);
    const SE2& x0 = poses[k];
    const SE2 x1 = poses[k + 1].Retract({1.0, 0.5, 0.2});
    Matrix3 J0, J1;
    FactorError(f, x0, &x1, &J0, &J1);
    const Matrix3 n0 = NumericJacobian<3>(
        [&](const SE2& y) { return FactorError(f, y, &x1); }, x0);
    const Matrix3 n1 = NumericJacobian<3>(
        [&](const SE2& y) { return FactorError(f, x0, &y); }, x1);
    EXPECT_TRUE(J0.isApprox(n0, 1e-7)) << k;
    EXPECT_TRUE(J1.isApprox(n1, 1e-7)) << k;
  }
}

// The point-variable form applies the biases too.
TEST(BearingRange, ToAPointVariableAppliesTheBiases) {
  const SE2 x(0, 0, 0);
  Factor f = Factor::BearingRange(0, 1, 0.0, 2.0,
                                  DiagonalNoise(Eigen::Vector2d(0.1, 0.5)));
  f.bias = 0.1;
  f.set_bias_component(1, 0.5);
  const WhitenedBlocks<2, 3, 2> w = LinearizeFactor(f, x, Vector2(2, 0));
  EXPECT_NEAR(w.b[0], 0.1 / 0.1, 1e-12);
  EXPECT_NEAR(w.b[1], 0.5 / 0.5, 1e-12);
}

}  // namespace
}  // namespace sigmad
