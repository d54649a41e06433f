#include "sigmad/lie/so3.h"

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
using testing::RandomRotations;
using testing::RandomRotationVectors;

constexpr double kPi = std::numbers::pi;
constexpr double kJacobianTol = 1e-7;

TEST(SO3, ExpOfAQuarterTurnAboutZ) {
  // q = (cos π/4, 0, 0, sin π/4); x̂ ↦ ŷ, ŷ ↦ −x̂, ẑ fixed.
  const SO3 r = SO3::Exp({0.0, 0.0, kPi / 2});
  const Eigen::Quaterniond q = r.Quaternion();
  EXPECT_NEAR(q.w(), std::sqrt(0.5), 2e-16);
  EXPECT_NEAR(q.z(), std::sqrt(0.5), 2e-16);
  EXPECT_EQ(q.x(), 0.0);
  EXPECT_EQ(q.y(), 0.0);
  EXPECT_TRUE(
      r.Rotate({1.0, 0.0, 0.0}).isApprox(Vector3(0.0, 1.0, 0.0), 1e-15));
  Matrix3 expected;
  expected << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  EXPECT_TRUE(r.Matrix().isApprox(expected, 1e-15)) << r.Matrix();
}

TEST(SO3, ExpMatchesTheMatrixExponentialSeries) {
  for (const Vector3& phi : RandomRotationVectors(50, 1)) {
    const Matrix3 series = FactorialSeries<3>(SO3::Hat(phi), 0);
    EXPECT_LT((SO3::Exp(phi).Matrix() - series).cwiseAbs().maxCoeff(), 1e-15)
        << phi.transpose();
  }
}

TEST(SO3, LogExpIsIdentityOnTangentsBelowAHalfTurn) {
  for (const Vector3& phi : RandomRotationVectors(300, 2)) {
    const Vector3 back = SO3::Exp(phi).Log();
    // Absolute: near a half turn the angle is recovered to 1e-15, not only
    // relative to π.
    EXPECT_LT((back - phi).norm(), 4e-15 * std::max(1.0, phi.norm()))
        << phi.transpose() << " -> " << back.transpose();
  }
}

TEST(SO3, ExpLogIsIdentityOnRotations) {
  for (const SO3& r : RandomRotations(300, 3)) {
    const Vector3 phi = r.Log();
    EXPECT_LE(phi.norm(), kPi);
    EXPECT_TRUE(ElementsNear(SO3::Exp(phi), r, 1e-15));
    EXPECT_LT((SO3::Exp(phi).Matrix() - r.Matrix()).cwiseAbs().maxCoeff(),
              4e-15);
  }
}

TEST(SO3, LogKeepsItsPrecisionNearAHalfTurn) {
  // The matrix form θ = acos((tr R − 1)/2) loses half the digits here (about
  // 1e-8 at π − 1e-9); the quaternion form keeps them.
  RandomLieSampler s(4);
  for (double eps : {1e-3, 1e-6, 1e-9, 1e-12}) {
    const Vector3 u = s.Axis();
    const Vector3 phi = (kPi - eps) * u;
    const Vector3 back = SO3::Exp(phi).Log();
    EXPECT_NEAR(back.norm(), kPi - eps, 2e-15) << eps;
    EXPECT_LT((back - phi).norm(), 2e-15) << eps;
    // Past π the angle comes back on the other side, about −u.
    const Vector3 beyond = SO3::Exp((kPi + eps) * u).Log();
    EXPECT_LT((beyond + (kPi - eps) * u).norm(), 2e-15) << eps;
  }
}

TEST(SO3, LogAtExactlyAHalfTurnIsFinite) {
  const SO3 r = SO3::FromQuaternion(0.0, 0.0, 0.6, 0.8);
  const Vector3 phi = r.Log();
  EXPECT_TRUE(phi.allFinite());
  EXPECT_NEAR(phi.norm(), kPi, 1e-15);
  EXPECT_TRUE(ElementsNear(SO3::Exp(phi), r, 1e-15));
}

TEST(SO3, LogDoesNotDependOnTheQuaternionsNorm) {
  // A quaternion 1e-6 off unit norm (inside the tolerance, normalized) and
  // the products that drift do not move Log.
  const SO3 a = SO3::FromQuaternion(0.5 * (1 + 1e-6), 0.5, -0.5, 0.5);
  EXPECT_NEAR(a.Quaternion().norm(), 1.0, 1e-15);
  SO3 chain;
  const SO3 step = SO3::Exp({0.01, -0.02, 0.03});
  for (int i = 0; i < 10000; ++i) chain = chain * step;
  EXPECT_LT(
      (chain.Log() - SO3::Exp(10000 * Vector3(0.01, -0.02, 0.03)).Log()).norm(),
      1e-11);
}

TEST(SO3, GroupAxioms) {
  const std::vector<SO3> r = RandomRotations(50, 5);
  ExpectGroupAxioms(r, 1e-15);
  for (std::size_t i = 0; i + 1 < r.size(); ++i) {
    EXPECT_TRUE((r[i] * r[i + 1])
                    .Matrix()
                    .isApprox(r[i].Matrix() * r[i + 1].Matrix(), 1e-14));
  }
}

TEST(SO3, RetractInvertsLocalCoordinatesAndAdjointConjugatesExp) {
  ExpectRetractAndAdjoint(RandomRotations(40, 6), RandomRotationVectors(40, 7),
                          1e-14, 1e-14);
}

TEST(SO3, RotateAndUnrotateMatchTheMatrix) {
  const Vector3 p(1.5, -2.0, 0.25);
  for (const SO3& r : RandomRotations(30, 10)) {
    EXPECT_TRUE(r.Rotate(p).isApprox(r.Matrix() * p, 1e-15));
    EXPECT_TRUE(r.Unrotate(p).isApprox(r.Matrix().transpose() * p, 1e-15));
    EXPECT_TRUE(r.Unrotate(r.Rotate(p)).isApprox(p, 1e-14));
  }
}

TEST(SO3, HatAndVee) {
  const Vector3 a(0.3, -1.2, 2.0), b(-0.7, 0.4, 1.1);
  EXPECT_TRUE((SO3::Hat(a) * b).isApprox(a.cross(b), 1e-15));
  EXPECT_EQ(SO3::Vee(SO3::Hat(a)), a);
  EXPECT_TRUE((SO3::Hat(a) + SO3::Hat(a).transpose()).isZero(0.0));
}

TEST(SO3Quaternion, NormWithinToleranceIsNormalized) {
  for (double scale : {1.0 + 9e-6, 1.0 - 9e-6, 1.0 + 1e-12}) {
    const SO3 r = SO3::FromQuaternion(scale * 0.5, scale * 0.5, scale * -0.5,
                                      scale * 0.5);
    const Eigen::Quaterniond q = r.Quaternion();
    EXPECT_NEAR(q.norm(), 1.0, 1e-15) << scale;
    EXPECT_NEAR(q.w(), 0.5, 1e-15);
    EXPECT_NEAR(q.y(), -0.5, 1e-15);
  }
}

TEST(SO3Quaternion, NormBeyondToleranceIsRefusedNamingTheNorm) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    double w, x, y, z;
  };
  for (const Case& c :
       {Case{1.0 + 1.1e-5, 0, 0, 0}, Case{1.0 - 1.1e-5, 0, 0, 0},
        Case{0, 0, 0, 0}, Case{0.1, 0.2, 0.3, 0.4}, Case{nan, 0, 0, 1},
        Case{inf, 0, 0, 0}, Case{2.0, 0.0, 0.0, 0.0}}) {
    try {
      SO3::FromQuaternion(c.w, c.x, c.y, c.z);
      ADD_FAILURE() << "accepted (" << c.w << ", " << c.x << ", " << c.y << ", "
                    << c.z << ")";
    } catch (const InvalidArgumentError& e) {
      EXPECT_NE(std::string(e.what()).find("quaternion"), std::string::npos);
      EXPECT_NE(std::string(e.what()).find("norm"), std::string::npos)
          << e.what();
    }
  }
  try {
    SO3::FromQuaternion(0.1, 0.2, 0.3, 0.4);
  } catch (const InvalidArgumentError& e) {
    EXPECT_EQ(std::string(e.what()),
              "quaternion (w, x, y, z) = (0.1, 0.2, 0.3, 0.4) has norm "
              "0.547722558: a rotation needs norm 1 within 1e-05");
  }
}

TEST(SO3Quaternion, CanonicalFormHasNonNegativeW) {
  // Exp past a half turn stores w < 0; the canonical form flips the sign and
  // is the same rotation.
  const SO3 r = SO3::Exp(Vector3(0.0, 0.0, 2 * kPi - 0.3));
  const Eigen::Quaterniond q = r.Quaternion();
  EXPECT_GE(q.w(), 0.0);
  EXPECT_NEAR(q.w(), std::cos(0.15), 1e-15);
  EXPECT_NEAR(q.z(), -std::sin(0.15), 1e-15);
  // At w = 0 the first nonzero vector component is made positive.
  const Eigen::Quaterniond half =
      SO3::FromQuaternion(0, 0, -0.6, 0.8).Quaternion();
  EXPECT_EQ(half.w(), 0.0);
  EXPECT_TRUE(half.coeffs().isApprox(Eigen::Vector4d(0.0, 0.6, -0.8, 0.0),
                                     1e-15));  // x y z w
  for (const SO3& a : RandomRotations(50, 11)) {
    const Eigen::Quaterniond c = a.Quaternion();
    EXPECT_GE(c.w(), 0.0);
    EXPECT_TRUE(ElementsNear(SO3::FromQuaternion(c.w(), c.x(), c.y(), c.z()), a,
                             1e-15));
  }
}

TEST(SO3RollPitchYaw, IsZyx) {
  // R = Rz(yaw) Ry(pitch) Rx(roll).
  const double roll = 0.3, pitch = -0.7, yaw = 2.1;
  const SO3 expected =
      SO3::Exp({0, 0, yaw}) * SO3::Exp({0, pitch, 0}) * SO3::Exp({roll, 0, 0});
  EXPECT_TRUE(
      ElementsNear(SO3::FromRollPitchYaw(roll, pitch, yaw), expected, 1e-15));
  // A yaw of 90° points the body's x along the world's y; a positive pitch
  // points it down.
  EXPECT_TRUE(SO3::FromRollPitchYaw(0, 0, kPi / 2)
                  .Rotate({1, 0, 0})
                  .isApprox(Vector3(0, 1, 0), 1e-15));
  EXPECT_LT(SO3::FromRollPitchYaw(0, 0.2, 0).Rotate({1, 0, 0}).z(), -0.19);
  // A positive roll turns the body's y up (towards +z).
  EXPECT_GT(SO3::FromRollPitchYaw(0.2, 0, 0).Rotate({0, 1, 0}).z(), 0.19);
}

TEST(SO3RollPitchYaw, RoundTrips) {
  RandomLieSampler s(12);
  for (int i = 0; i < 200; ++i) {
    const double roll = s.Angle(2 * kPi) - kPi;
    const double pitch = s.Angle(kPi - 0.02) - (kPi / 2 - 0.01);
    const double yaw = s.Angle(2 * kPi) - kPi;
    const Vector3 rpy = SO3::FromRollPitchYaw(roll, pitch, yaw).RollPitchYaw();
    EXPECT_NEAR(rpy[0], roll, 1e-13);
    EXPECT_NEAR(rpy[1], pitch, 1e-13);
    EXPECT_NEAR(rpy[2], yaw, 1e-13);
  }
  // Every rotation's angles rebuild it, also at and near gimbal lock.
  for (const SO3& r : RandomRotations(100, 13)) {
    const Vector3 rpy = r.RollPitchYaw();
    EXPECT_LE(std::abs(rpy[1]), kPi / 2);
    EXPECT_TRUE(
        ElementsNear(SO3::FromRollPitchYaw(rpy[0], rpy[1], rpy[2]), r, 1e-14));
  }
  for (double pitch : {kPi / 2, kPi / 2 - 1e-9, -kPi / 2 + 1e-7}) {
    const SO3 r = SO3::FromRollPitchYaw(0.4, pitch, -1.0);
    const Vector3 rpy = r.RollPitchYaw();
    EXPECT_NEAR(rpy[1], pitch,
                1e-15 + std::abs(kPi / 2 - std::abs(pitch)) * 1e-6);
    EXPECT_TRUE(
        ElementsNear(SO3::FromRollPitchYaw(rpy[0], rpy[1], rpy[2]), r, 1e-14));
  }
}

// Every Jacobian against central differences, over the edge angles (near 0,
// the series switches, near a half turn) and random ones.
TEST(SO3Jacobians, ExpIsRightJacobian) {
  ExpectExpJacobianIsNumeric<SO3>(RandomRotationVectors(100, 14), kJacobianTol);
}

TEST(SO3Jacobians, RightJacobianMatchesItsSeries) {
  // Jr(φ) = Σ (−[φ]×)ᵏ/(k+1)!.
  for (const Vector3& phi : RandomRotationVectors(50, 15)) {
    const Matrix3 series = FactorialSeries<3>(-SO3::Hat(phi), 1);
    EXPECT_LT((SO3::RightJacobian(phi) - series).cwiseAbs().maxCoeff(), 1e-15)
        << phi.transpose();
  }
}

TEST(SO3Jacobians, LogIsRightJacobianInverse) {
  ExpectLogJacobianIsNumeric(
      RandomRotations(100, 16),
      [](const SO3& r) { return r.Log().norm() > kPi - 1e-4; }, kJacobianTol);
}

TEST(SO3Jacobians, RightJacobianInverseInverts) {
  ExpectRightJacobianInverseInverts<SO3>(RandomRotationVectors(100, 17), 1e-14);
}

TEST(SO3Jacobians, ComposeInverseBetween) {
  ExpectGroupOperationJacobiansAreNumeric(RandomRotations(60, 18),
                                          kJacobianTol);
}

TEST(SO3Jacobians, RotateAndUnrotate) {
  const Vector3 p(3.0, -1.5, 0.5);
  for (const SO3& r : RandomRotations(40, 19)) {
    Matrix3 J_r, J_p, K_r, K_p;
    r.Rotate(p, &J_r, &J_p);
    r.Unrotate(p, &K_r, &K_p);
    EXPECT_TRUE(J_r.isApprox(
        NumericJacobian<3>([&](const SO3& y) { return y.Rotate(p); }, r),
        kJacobianTol));
    EXPECT_TRUE(
        J_p.isApprox(NumericVectorJacobian<3, 3>(
                         [&](const Vector3& v) { return r.Rotate(v); }, p),
                     kJacobianTol));
    EXPECT_TRUE(K_r.isApprox(
        NumericJacobian<3>([&](const SO3& y) { return y.Unrotate(p); }, r),
        kJacobianTol));
    EXPECT_TRUE(
        K_p.isApprox(NumericVectorJacobian<3, 3>(
                         [&](const Vector3& v) { return r.Unrotate(v); }, p),
                     kJacobianTol));
  }
}

}  // namespace
}  // namespace sigmad
