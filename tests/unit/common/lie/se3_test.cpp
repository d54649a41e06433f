#include "sigmad/lie/se3.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "../testing/lie_group_checks.h"
#include "../testing/lie_series.h"
#include "../testing/numerical_derivative.h"
#include "../testing/random_rotations.h"
#include "sigmad/error.h"

namespace sigmad {
namespace {

using testing::ElementsNear;
using testing::ExpectExpJacobianIsNumeric;
using testing::ExpectGroupAxioms;
using testing::ExpectGroupOperationJacobiansAreNumeric;
using testing::ExpectLogJacobianIsNumeric;
using testing::ExpectRetractAndAdjoint;
using testing::ExpectRightJacobianInverseInverts;
using testing::FactorialSeries;
using testing::NumericJacobian;
using testing::NumericVectorJacobian;
using testing::RandomLieSampler;
using testing::RandomPoses3;
using testing::RandomTangents3;

constexpr double kPi = std::numbers::pi;
constexpr double kJacobianTol = 1e-7;

Vector6 Xi(double x, double y, double z, double px, double py, double pz) {
  Vector6 xi;
  xi << x, y, z, px, py, pz;
  return xi;
}

// The 4×4 homogeneous matrix [R t; 0 1] and the hat [[φ]× ρ; 0 0] of ξ.
Eigen::Matrix4d Homogeneous(const SE3& x) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = x.rotation().Matrix();
  m.topRightCorner<3, 1>() = x.translation();
  return m;
}

Eigen::Matrix4d Hat4(const Vector6& xi) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m.topLeftCorner<3, 3>() = SO3::Hat(xi.tail<3>());
  m.topRightCorner<3, 1>() = xi.head<3>();
  return m;
}

// ad(ξ) = [[φ]×, [ρ]×; 0, [φ]×], the adjoint of the algebra: Jr(ξ) =
// Σ (−ad ξ)ᵏ/(k+1)!.
Matrix6 SmallAdjoint(const Vector6& xi) {
  Matrix6 ad = Matrix6::Zero();
  ad.topLeftCorner<3, 3>() = SO3::Hat(xi.tail<3>());
  ad.topRightCorner<3, 3>() = SO3::Hat(xi.head<3>());
  ad.bottomRightCorner<3, 3>() = SO3::Hat(xi.tail<3>());
  return ad;
}

TEST(SE3, ExpOfAQuarterTurnAboutZWithATranslationIsAHelix) {
  // ξ = (ρ, φ) = ((1, 0, 0.5), (0, 0, π/2)), θ = π/2:
  //   b = (1 − cos θ)/θ² = 4/π², c = (θ − sin θ)/θ³ = 8(π/2 − 1)/π³,
  //   φ × ρ = (0, π/2, 0), φ × (φ × ρ) = (−π²/4, 0, 0),
  //   t = V ρ = ρ + b φ×ρ + c φ×(φ×ρ)
  //     = (1 − 2(π/2 − 1)/π, 2/π, 0.5) = (2/π, 2/π, 0.5):
  // unit speed forward along x while turning a quarter turn ends on the
  // chord (sin θ/θ, (1 − cos θ)/θ), and the climb along the axis is ρz.
  const SE3 x = SE3::Exp(Xi(1.0, 0.0, 0.5, 0.0, 0.0, kPi / 2));
  EXPECT_NEAR(x.x(), 2 / kPi, 1e-15);
  EXPECT_NEAR(x.y(), 2 / kPi, 1e-15);
  EXPECT_NEAR(x.z(), 0.5, 1e-15);
  const Vector7 v = x.Vector();
  EXPECT_NEAR(v[3], std::sqrt(0.5), 2e-16);
  EXPECT_NEAR(v[6], std::sqrt(0.5), 2e-16);
  EXPECT_EQ(v[4], 0.0);
  EXPECT_EQ(v[5], 0.0);
  EXPECT_TRUE(x.Log().isApprox(Xi(1.0, 0.0, 0.5, 0.0, 0.0, kPi / 2), 1e-15))
      << x.Log().transpose();
}

TEST(SE3, FixedInverseAndActions) {
  // x = (t, Rz(90°)) with t = (1, 2, 3); Rᵀ (a, b, c) = (b, −a, c).
  const SE3 x(Vector3(1, 2, 3), SO3::Exp({0, 0, kPi / 2}));
  // x⁻¹ = (−Rᵀ t, Rᵀ) = ((−2, 1, −3), Rz(−90°)).
  const SE3 inv = x.Inverse();
  EXPECT_TRUE(inv.translation().isApprox(Vector3(-2, 1, -3), 1e-15));
  EXPECT_NEAR(inv.rotation().Log().z(), -kPi / 2, 1e-15);
  // R (1, 0, 0) + t = (0, 1, 0) + (1, 2, 3).
  EXPECT_TRUE(x.TransformFrom({1, 0, 0}).isApprox(Vector3(1, 3, 3), 1e-15));
  // Rᵀ ((1, 3, 3) − t) = Rᵀ (0, 1, 0) = (1, 0, 0).
  EXPECT_TRUE(x.TransformTo({1, 3, 3}).isApprox(Vector3(1, 0, 0), 1e-15));
}

TEST(SE3, ExpOfPureTranslationAndPureRotation) {
  EXPECT_TRUE(ElementsNear(SE3::Exp(Xi(1, 2, 3, 0, 0, 0)),
                           SE3(Vector3(1, 2, 3), SO3()), 0.0));
  const Vector3 phi(0.3, -0.2, 0.9);
  EXPECT_TRUE(ElementsNear(SE3::Exp(Xi(0, 0, 0, phi.x(), phi.y(), phi.z())),
                           SE3(Vector3::Zero(), SO3::Exp(phi)), 0.0));
}

TEST(SE3, ExpMatchesTheMatrixExponentialSeries) {
  for (const Vector6& xi : RandomTangents3(50, 1)) {
    const Eigen::Matrix4d series = FactorialSeries<4>(Hat4(xi), 0);
    EXPECT_LT((Homogeneous(SE3::Exp(xi)) - series).cwiseAbs().maxCoeff(), 1e-14)
        << xi.transpose();
  }
}

TEST(SE3, LogExpIsIdentityOnTangentsBelowAHalfTurn) {
  for (const Vector6& xi : RandomTangents3(300, 2)) {
    const Vector6 back = SE3::Exp(xi).Log();
    EXPECT_LT((back - xi).norm(), 1e-13)
        << xi.transpose() << " -> " << back.transpose();
  }
}

TEST(SE3, ExpLogIsIdentityOnPosesIncludingNearAHalfTurn) {
  for (const SE3& x : RandomPoses3(300, 3)) {
    const Vector6 xi = x.Log();
    EXPECT_LE(xi.tail<3>().norm(), kPi);
    EXPECT_TRUE(ElementsNear(SE3::Exp(xi), x, 1e-13));
  }
}

TEST(SE3, LogKeepsItsPrecisionNearAHalfTurn) {
  RandomLieSampler s(4);
  for (double eps : {1e-3, 1e-6, 1e-9}) {
    Vector6 xi;
    xi << s.Translation(5.0), (kPi - eps) * s.Axis();
    const Vector6 back = SE3::Exp(xi).Log();
    EXPECT_LT((back - xi).norm(), 1e-14) << eps << ": " << back.transpose();
  }
  // At exactly a half turn Log is finite and Exp brings it back.
  const SE3 half(Vector3(3, -1, 2), SO3::FromQuaternion(0, 0.6, 0, 0.8));
  EXPECT_TRUE(half.Log().allFinite());
  EXPECT_TRUE(ElementsNear(SE3::Exp(half.Log()), half, 1e-14));
}

TEST(SE3, GroupAxioms) {
  // Translations up to 35 long: 1e-13 is a few ulps of them.
  const std::vector<SE3> p = RandomPoses3(50, 5);
  ExpectGroupAxioms(p, 1e-13);
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    EXPECT_TRUE(
        Homogeneous(p[i] * p[i + 1])
            .isApprox(Homogeneous(p[i]) * Homogeneous(p[i + 1]), 1e-14));
  }
}

TEST(SE3, RetractInvertsLocalCoordinatesAndAdjointConjugatesExp) {
  ExpectRetractAndAdjoint(RandomPoses3(40, 6), RandomTangents3(40, 7), 1e-12,
                          1e-11);
}

TEST(SE3, TransformToInvertsTransformFrom) {
  const Vector3 q(3.0, -1.5, 7.0);
  for (const SE3& x : RandomPoses3(30, 10)) {
    EXPECT_TRUE(x.TransformTo(x.TransformFrom(q)).isApprox(q, 1e-14));
    EXPECT_TRUE(x.TransformFrom(q).isApprox(
        (Homogeneous(x) * q.homogeneous()).head<3>(), 1e-14));
    EXPECT_TRUE(x.TransformTo(q).isApprox(x.Inverse().TransformFrom(q), 1e-13));
  }
}

TEST(SE3, VectorIsTheWireForm) {
  const SE3 x(Vector3(1, -2, 3), SO3::Exp(Vector3(0.0, 0.0, 2 * kPi - 0.3)));
  const Vector7 v = x.Vector();  // x y z qw qx qy qz, qw ≥ 0
  EXPECT_EQ(v.head<3>(), Vector3(1, -2, 3));
  EXPECT_NEAR(v[3], std::cos(0.15), 1e-15);
  EXPECT_NEAR(v[6], -std::sin(0.15), 1e-15);
  EXPECT_TRUE(ElementsNear(SE3::FromVector(v), x, 1e-15));
  for (const SE3& p : RandomPoses3(50, 11)) {
    EXPECT_TRUE(ElementsNear(SE3::FromVector(p.Vector()), p, 1e-15));
  }
}

TEST(SE3, FromVectorRefusesBadQuaternionsAndTranslations) {
  Vector7 v;
  v << 1, 2, 3, 0.5, 0.5, 0.5, 0.5;
  EXPECT_NO_THROW(SE3::FromVector(v));
  v[3] = 0.5 * (1 + 4.4e-5);  // ‖q‖ ≈ 1 + 1.1e-5: just past the tolerance
  EXPECT_THROW(SE3::FromVector(v), InvalidArgumentError);
  v[3] = 0.5 * (1 + 1.5e-5);  // ‖q‖ ≈ 1 + 3.75e-6: normalized
  EXPECT_NEAR(SE3::FromVector(v).Vector().tail<4>().norm(), 1.0, 1e-15);
  v[3] = 0.5;
  v[1] = std::numeric_limits<double>::quiet_NaN();
  try {
    SE3::FromVector(v);
    ADD_FAILURE() << "accepted a NaN translation";
  } catch (const InvalidArgumentError& e) {
    EXPECT_NE(std::string(e.what()).find("translation"), std::string::npos);
  }
  v[1] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(SE3::FromVector(v), InvalidArgumentError);
}

// Every Jacobian against central differences, over the edge angles (near 0,
// either side of the series switches, near a half turn) and random poses.
TEST(SE3Jacobians, ExpIsRightJacobian) {
  ExpectExpJacobianIsNumeric<SE3>(RandomTangents3(100, 12), kJacobianTol);
}

TEST(SE3Jacobians, RightJacobianMatchesItsSeries) {
  for (const Vector6& xi : RandomTangents3(50, 13)) {
    const Matrix6 series = FactorialSeries<6>(-SmallAdjoint(xi), 1);
    EXPECT_LT((SE3::RightJacobian(xi) - series).cwiseAbs().maxCoeff(), 1e-14)
        << xi.transpose();
  }
}

TEST(SE3Jacobians, LogIsRightJacobianInverse) {
  ExpectLogJacobianIsNumeric(
      RandomPoses3(100, 14),
      [](const SE3& x) { return x.rotation().Log().norm() > kPi - 1e-4; },
      kJacobianTol);
}

TEST(SE3Jacobians, RightJacobianInverseInverts) {
  ExpectRightJacobianInverseInverts<SE3>(RandomTangents3(100, 15), 1e-13);
}

TEST(SE3Jacobians, ComposeInverseBetween) {
  ExpectGroupOperationJacobiansAreNumeric(RandomPoses3(60, 16), kJacobianTol);
}

TEST(SE3Jacobians, BetweenErrorOfAFactor) {
  // The odom3 error e = Log(z⁻¹ ∘ xᵢ⁻¹ ∘ xⱼ) and its chain rule through the
  // Jacobians above: ∂e/∂xᵢ = Jr⁻¹(e) · ∂(z⁻¹ xᵢ⁻¹ xⱼ)/∂xᵢ.
  const std::vector<SE3> p = RandomPoses3(30, 17);
  for (std::size_t i = 0; i + 2 < p.size(); ++i) {
    const SE3 &xi = p[i], &xj = p[i + 1];
    const SE3 z =
        xi.Between(xj) * SE3::Exp(Xi(0.1, -0.2, 0.05, 0.02, 0.1, -0.3));
    const auto error = [&](const SE3& a, const SE3& b) {
      return z.Between(a.Between(b)).Log();
    };
    Matrix6 J_bt_i, J_bt_j, J_zb, J_log;
    const SE3 rel = xi.Between(xj, &J_bt_i, &J_bt_j);
    const SE3 err = z.Between(rel, nullptr, &J_zb);
    err.Log(&J_log);
    const Matrix6 J_i = J_log * J_zb * J_bt_i;
    const Matrix6 J_j = J_log * J_zb * J_bt_j;
    EXPECT_TRUE(J_i.isApprox(
        NumericJacobian<6>([&](const SE3& a) { return error(a, xj); }, xi),
        kJacobianTol));
    EXPECT_TRUE(J_j.isApprox(
        NumericJacobian<6>([&](const SE3& b) { return error(xi, b); }, xj),
        kJacobianTol));
  }
}

TEST(SE3Jacobians, TransformFromAndTo) {
  const Vector3 q(3.0, -1.5, 7.0);
  for (const SE3& x : RandomPoses3(40, 18)) {
    Matrix36 J_x, K_x;
    Matrix3 J_q, K_q;
    x.TransformFrom(q, &J_x, &J_q);
    x.TransformTo(q, &K_x, &K_q);
    EXPECT_TRUE(J_x.isApprox(
        NumericJacobian<3>([&](const SE3& y) { return y.TransformFrom(q); }, x),
        kJacobianTol));
    EXPECT_TRUE(J_q.isApprox(
        NumericVectorJacobian<3, 3>(
            [&](const Vector3& v) { return x.TransformFrom(v); }, q),
        kJacobianTol));
    EXPECT_TRUE(K_x.isApprox(
        NumericJacobian<3>([&](const SE3& y) { return y.TransformTo(q); }, x),
        kJacobianTol));
    EXPECT_TRUE(
        K_q.isApprox(NumericVectorJacobian<3, 3>(
                         [&](const Vector3& v) { return x.TransformTo(v); }, q),
                     kJacobianTol));
  }
}

}  // namespace
}  // namespace sigmad
