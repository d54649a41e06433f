#include "sigmad/lie/so2.h"

#include <gtest/gtest.h>

#include <numbers>

namespace sigmad {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(SO2, ExpLogRoundTripOverTheCircle) {
  for (double a = -kPi + 1e-9; a < kPi; a += 0.01) {
    EXPECT_NEAR(SO2::Exp(a).Log(), a, 1e-12) << a;
  }
}

TEST(SO2, LogIsInMinusPiToPi) {
  for (double a : {3.5, -3.5, 7.0, -10.0, 100.0}) {
    const double log = SO2(a).Log();
    EXPECT_LE(std::abs(log), kPi) << a;
    EXPECT_NEAR(std::cos(log), std::cos(a), 1e-12);
    EXPECT_NEAR(std::sin(log), std::sin(a), 1e-12);
  }
}

TEST(SO2, GroupAxioms) {
  const SO2 a(0.3), b(-2.0), c(2.9);
  EXPECT_NEAR((a * b * c).Log(), (a * (b * c)).Log(), 1e-12);
  EXPECT_NEAR((a * a.Inverse()).Log(), 0.0, 1e-15);
  EXPECT_NEAR(a.Between(b).Log(), WrapAngle(-2.3), 1e-12);
  EXPECT_NEAR((SO2() * a).Log(), a.Log(), 0.0);
}

TEST(SO2, RotateMatchesMatrixAndUnrotateInverts) {
  const SO2 r(1.1);
  const Eigen::Vector2d p(2.0, -0.5);
  EXPECT_TRUE(r.Rotate(p).isApprox(r.Matrix() * p, 1e-14));
  EXPECT_TRUE(r.Unrotate(r.Rotate(p)).isApprox(p, 1e-14));
}

TEST(SO2, FromCosSinNormalizes) {
  const SO2 r = SO2::FromCosSin(3.0, 4.0);
  EXPECT_NEAR(r.c(), 0.6, 1e-15);
  EXPECT_NEAR(r.s(), 0.8, 1e-15);
}

TEST(WrapAngle, MapsIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(WrapAngle(0.5), 0.5);
  EXPECT_NEAR(WrapAngle(kPi), -kPi, 1e-15);
  EXPECT_NEAR(WrapAngle(-kPi), -kPi, 0.0);
  EXPECT_NEAR(WrapAngle(3 * kPi + 0.25), -kPi + 0.25, 1e-12);
  EXPECT_NEAR(WrapAngle(-7.0), -7.0 + 2 * kPi, 1e-12);
}

}  // namespace
}  // namespace sigmad
