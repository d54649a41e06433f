#include "sigmad/graph/bearing_range_factor.h"

#include <gtest/gtest.h>

#include <numbers>

#include "../testing/numerical_derivative.h"
#include "../testing/random_poses.h"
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
    if (robust) f.robust = RobustKernel{RobustKind::kHuber, 0.5};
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

}  // namespace
}  // namespace sigmad
