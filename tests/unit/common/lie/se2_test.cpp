#include "sigmad/lie/se2.h"

#include <gtest/gtest.h>

#include <numbers>

#include "../testing/numerical_derivative.h"
#include "../testing/random_poses.h"

namespace sigmad {
namespace {

using testing::NumericGroupJacobian;
using testing::NumericJacobian;
using testing::NumericVectorJacobian;
using testing::RandomPoses;
using testing::RandomTangents;

constexpr double kJacobianTol = 1e-7;

::testing::AssertionResult PosesNear(const SE2& a, const SE2& b, double tol) {
  const Vector3 d = a.LocalCoordinates(b);
  if (d.lpNorm<Eigen::Infinity>() <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "(" << a.Vector().transpose() << ") vs (" << b.Vector().transpose()
         << ")";
}

TEST(SE2, ExpOfPureTranslationAndPureRotation) {
  EXPECT_TRUE(PosesNear(SE2::Exp({1.0, 2.0, 0.0}), SE2(1.0, 2.0, 0.0), 1e-15));
  EXPECT_TRUE(PosesNear(SE2::Exp({0.0, 0.0, 0.7}), SE2(0.0, 0.0, 0.7), 1e-15));
}

TEST(SE2, ExpIsAnArc) {
  // A unit-speed arc of angle φ with forward velocity 1: the chord.
  const double phi = std::numbers::pi / 2;
  const SE2 x = SE2::Exp({phi, 0.0, phi});
  EXPECT_NEAR(x.x(), 1.0, 1e-14);
  EXPECT_NEAR(x.y(), 1.0, 1e-14);
  EXPECT_NEAR(x.theta(), phi, 1e-14);
}

TEST(SE2, LogExpIsIdentityOnTangents) {
  for (const Vector3& xi : RandomTangents(200, 1)) {
    EXPECT_TRUE(SE2::Exp(xi).Log().isApprox(xi, 1e-11) || xi.norm() < 1e-12)
        << xi.transpose() << " -> " << SE2::Exp(xi).Log().transpose();
  }
}

TEST(SE2, ExpLogIsIdentityOnPosesIncludingNearPi) {
  for (const SE2& x : RandomPoses(200, 2)) {
    EXPECT_TRUE(PosesNear(SE2::Exp(x.Log()), x, 1e-11));
  }
}

TEST(SE2, LogAtExactlyPiIsFinite) {
  const Vector3 xi = SE2(3.0, -1.0, std::numbers::pi).Log();
  EXPECT_TRUE(xi.allFinite());
  EXPECT_TRUE(PosesNear(SE2::Exp(xi), SE2(3.0, -1.0, std::numbers::pi), 1e-12));
}

TEST(SE2, GroupAxioms) {
  const std::vector<SE2> p = RandomPoses(50, 3);
  for (std::size_t i = 0; i + 2 < p.size(); ++i) {
    const SE2 &a = p[i], &b = p[i + 1], &c = p[i + 2];
    EXPECT_TRUE(PosesNear((a * b) * c, a * (b * c), 1e-11));
    EXPECT_TRUE(PosesNear(a * a.Inverse(), SE2(), 1e-12));
    EXPECT_TRUE(PosesNear(a.Inverse() * a, SE2(), 1e-12));
    EXPECT_TRUE(PosesNear(a.Between(b), a.Inverse() * b, 1e-12));
    EXPECT_TRUE(PosesNear(SE2() * a, a, 0.0));
  }
}

TEST(SE2, RetractAndLocalCoordinatesAreInverse) {
  const std::vector<SE2> p = RandomPoses(30, 4);
  const std::vector<Vector3> xi = RandomTangents(30, 5);
  for (std::size_t i = 0; i < 30; ++i) {
    EXPECT_TRUE(
        p[i].LocalCoordinates(p[i].Retract(xi[i])).isApprox(xi[i], 1e-10));
  }
}

TEST(SE2, AdjointConjugatesExp) {
  const std::vector<SE2> p = RandomPoses(30, 6);
  const std::vector<Vector3> xi = RandomTangents(30, 7);
  for (std::size_t i = 0; i < 30; ++i) {
    const SE2 lhs = p[i] * SE2::Exp(xi[i]) * p[i].Inverse();
    EXPECT_TRUE(PosesNear(lhs, SE2::Exp(p[i].Adjoint() * xi[i]), 1e-10));
  }
}

TEST(SE2, TransformFromAppliesRotationThenTranslation) {
  const SE2 x(1.0, 2.0, std::numbers::pi / 2);
  const Vector2 q = x.TransformFrom(Vector2(1.0, 0.0));
  EXPECT_NEAR(q.x(), 1.0, 1e-15);
  EXPECT_NEAR(q.y(), 3.0, 1e-15);
}

// Every Jacobian against central differences, at random points and at angles
// near 0 and ±π.
TEST(SE2Jacobians, ExpIsRightJacobian) {
  for (const Vector3& xi : RandomTangents(100, 8)) {
    Matrix3 J;
    const SE2 x = SE2::Exp(xi, &J);
    const Matrix3 numeric = NumericVectorJacobian<3, 3>(
        [&](const Vector3& v) { return x.LocalCoordinates(SE2::Exp(v)); }, xi);
    EXPECT_TRUE(J.isApprox(numeric, kJacobianTol)) << xi.transpose();
  }
}

TEST(SE2Jacobians, Log) {
  for (const SE2& x : RandomPoses(100, 9)) {
    if (std::abs(std::abs(x.theta()) - std::numbers::pi) < 1e-3) continue;
    Matrix3 J;
    x.Log(&J);
    const Matrix3 numeric =
        NumericJacobian<3>([](const SE2& y) { return y.Log(); }, x);
    EXPECT_TRUE(J.isApprox(numeric, kJacobianTol)) << x.Vector().transpose();
  }
}

TEST(SE2Jacobians, RightJacobianInverseInverts) {
  for (const Vector3& xi : RandomTangents(100, 10)) {
    EXPECT_TRUE((SE2::RightJacobian(xi) * SE2::RightJacobianInverse(xi))
                    .isApprox(Matrix3::Identity(), 1e-12));
  }
}

TEST(SE2Jacobians, ComposeInverseBetween) {
  const std::vector<SE2> p = RandomPoses(60, 11);
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    const SE2 &a = p[i], &b = p[i + 1];
    Matrix3 J_ab_a, J_ab_b, J_inv_a, J_bt_a, J_bt_b;
    a.Compose(b, &J_ab_a, &J_ab_b);
    a.Inverse(&J_inv_a);
    a.Between(b, &J_bt_a, &J_bt_b);
    EXPECT_TRUE(J_ab_a.isApprox(
        NumericGroupJacobian([&](const SE2& x) { return x * b; }, a),
        kJacobianTol));
    EXPECT_TRUE(J_ab_b.isApprox(
        NumericGroupJacobian([&](const SE2& x) { return a * x; }, b),
        kJacobianTol));
    EXPECT_TRUE(J_inv_a.isApprox(
        NumericGroupJacobian([](const SE2& x) { return x.Inverse(); }, a),
        kJacobianTol));
    EXPECT_TRUE(J_bt_a.isApprox(
        NumericGroupJacobian([&](const SE2& x) { return x.Between(b); }, a),
        kJacobianTol));
    EXPECT_TRUE(J_bt_b.isApprox(
        NumericGroupJacobian([&](const SE2& x) { return a.Between(x); }, b),
        kJacobianTol));
  }
}

TEST(SE2Jacobians, TransformFrom) {
  const std::vector<SE2> p = RandomPoses(40, 12);
  const Vector2 q(3.0, -1.5);
  for (const SE2& x : p) {
    Matrix23 J_x;
    Matrix2 J_q;
    x.TransformFrom(q, &J_x, &J_q);
    EXPECT_TRUE(J_x.isApprox(
        NumericJacobian<2>([&](const SE2& y) { return y.TransformFrom(q); }, x),
        kJacobianTol));
    EXPECT_TRUE(J_q.isApprox(
        NumericVectorJacobian<2, 2>(
            [&](const Vector2& v) { return x.TransformFrom(v); }, q),
        kJacobianTol));
  }
}

}  // namespace
}  // namespace sigmad
