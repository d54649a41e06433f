#include "sigmad/graph/factor.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include "../testing/numerical_derivative.h"
#include "../testing/random_poses.h"
#include "sigmad/error.h"
#include "sigmad/graph/observation_model.h"

namespace sigmad {
namespace {

using testing::NumericJacobian;
using testing::RandomPoses;

constexpr double kTol = 1e-7;

const DiagonalNoise kNoise3(Eigen::Vector3d(0.1, 0.2, 0.05));
const DiagonalNoise kNoise2(Eigen::Vector2d(1.0, 2.0));
const DiagonalNoise kNoise1(Eigen::VectorXd::Constant(1, 0.5));

TEST(Factor, ErrorIsZeroAtTheMeasurement) {
  const SE2 xi(1, 2, 0.3), xj(2, 4, -2.9);
  EXPECT_LT(
      FactorError(Factor::Odom(0, 1, xi.Between(xj), kNoise3), xi, &xj).norm(),
      1e-14);
  EXPECT_LT(FactorError(Factor::Gps(0, xi, kNoise3), xi, nullptr).norm(),
            1e-15);
  EXPECT_LT(
      FactorError(Factor::GpsXy(0, xi.translation(), kNoise2), xi, nullptr)
          .norm(),
      1e-15);
}

TEST(Factor, BetweenErrorMatchesDefinition) {
  const SE2 z(1, 0, 0.1), xi(0, 0, 0), xj(1.1, 0.2, 0.15);
  const Vector3 e = FactorError(Factor::Between(0, 5, z, kNoise3), xi, &xj);
  EXPECT_TRUE(e.isApprox((z.Inverse() * xi.Inverse() * xj).Log(), 1e-14));
}

TEST(Factor, GpsXyErrorIsPositionDifference) {
  const SE2 x(3, 4, 1.0);
  const Vector3 e =
      FactorError(Factor::GpsXy(0, Vector2(1, 1), kNoise2), x, nullptr);
  EXPECT_DOUBLE_EQ(e.x(), 2.0);
  EXPECT_DOUBLE_EQ(e.y(), 3.0);
  EXPECT_DOUBLE_EQ(e.z(), 0.0);
}

TEST(Factor, RangeErrorIsDistancePlusBiasMinusMeasurement) {
  const SE2 x(3, 4, 1.0);
  Factor f = Factor::Range(7, 2, Vector2(0, 0), 4.0, kNoise1);
  EXPECT_EQ(f.dim(), 1);
  EXPECT_EQ(f.beacon, 2);
  EXPECT_DOUBLE_EQ(FactorError(f, x, nullptr).x(), 1.0);
  f.bias = 2.5;
  const Vector3 e = FactorError(f, x, nullptr);
  EXPECT_DOUBLE_EQ(e.x(), 3.5);
  EXPECT_EQ(e.tail<2>(), Vector2::Zero()) << "rows past dim() are 0";
  // On the beacon the range has no derivative: J is 0, not NaN.
  Matrix3 J;
  FactorError(f, SE2(0, 0, 0.3), nullptr, &J);
  EXPECT_EQ(J, Matrix3::Zero());
}

TEST(Factor, HeadingErrorWrapsAndTakesTheBias) {
  Factor f = Factor::Heading(0, 3.1, kNoise1);
  EXPECT_NEAR(FactorError(f, SE2(0, 0, -3.1), nullptr).x(), 2.0 * M_PI - 6.2,
              1e-12);
  f.bias = 0.2;
  EXPECT_NEAR(FactorError(f, SE2(0, 0, 3.0), nullptr).x(), 0.1, 1e-12);
}

TEST(Factor, OdometryScaleMultipliesTheMeasuredTranslation) {
  const SE2 xi(1, 2, 0.3);
  const SE2 z(2.0, 0.5, 0.2);
  Factor f = Factor::Odom(0, 1, z, kNoise3);
  f.scale = 1.5;
  // At xⱼ = xᵢ ∘ (1.5 t_z, θ_z) the scaled odometry is exact.
  const SE2 xj = xi * SE2(3.0, 0.75, 0.2);
  EXPECT_LT(FactorError(f, xi, &xj).norm(), 1e-14);
  f.scale = 1.0;
  EXPECT_GT(FactorError(f, xi, &xj).norm(), 0.1);
}

TEST(Factor, ConstructorsCheckDimensionAndSelfLoops) {
  EXPECT_THROW(Factor::Gps(0, SE2(), kNoise2), InvalidArgumentError);
  EXPECT_THROW(Factor::GpsXy(0, Vector2::Zero(), kNoise3),
               InvalidArgumentError);
  EXPECT_THROW(Factor::Odom(3, 3, SE2(), kNoise3), InvalidArgumentError);
  EXPECT_THROW(Factor::Range(0, 1, Vector2::Zero(), 2.0, kNoise2),
               InvalidArgumentError);
  EXPECT_THROW(Factor::Heading(0, 0.0, kNoise3), InvalidArgumentError);
}

TEST(Factor, NewestKey) {
  EXPECT_EQ(Factor::Between(9, 2, SE2(), kNoise3).NewestKey(), 9u);
  EXPECT_EQ(Factor::Odom(2, 3, SE2(), kNoise3).NewestKey(), 3u);
  EXPECT_EQ(Factor::Gps(4, SE2(), kNoise3).NewestKey(), 4u);
}

// Every factor's analytic Jacobians against central differences, at random
// poses (angles near 0 and ±π included) and a random measurement.
class FactorJacobianTest : public ::testing::TestWithParam<FactorType> {};

TEST_P(FactorJacobianTest, MatchesCentralDifferences) {
  const FactorType type = GetParam();
  const std::vector<SE2> poses = RandomPoses(40, 21);
  for (std::size_t k = 0; k + 2 < poses.size(); ++k) {
    const SE2& x0 = poses[k];
    const SE2& x1 = poses[k + 1];
    // A measurement near the truth keeps the error away from the ±π cut
    // of Log, where the error itself is discontinuous.
    const SE2 z_rel = x0.Between(x1).Retract({0.05, -0.03, 0.02});
    const SE2 z_abs = x0.Retract({0.1, 0.2, -0.04});
    Factor f;
    switch (type) {
      case FactorType::kOdom:
        f = Factor::Odom(0, 1, z_rel, kNoise3);
        break;
      case FactorType::kBetween:
        f = Factor::Between(0, 1, z_rel, kNoise3);
        break;
      case FactorType::kGps:
        f = Factor::Gps(0, z_abs, kNoise3);
        break;
      case FactorType::kGpsXy:
        f = Factor::GpsXy(0, z_abs.translation(), kNoise2);
        break;
      case FactorType::kPrior:
        f = Factor::Prior(0, z_abs, kNoise3);
        break;
      case FactorType::kRange: {
        const Vector2 beacon = x0.translation() + Vector2(3.0, -2.0);
        f = Factor::Range(0, 5, beacon,
                          (x0.translation() - beacon).norm() + 0.1, kNoise1);
        break;
      }
      case FactorType::kHeading:
        f = Factor::Heading(0, x0.theta() - 0.05, kNoise1);
        break;
      case FactorType::kBearingRange: {
        // To another robot: bearing and range of x1's position from x0.
        const Vector2 d = x0.rotation().Matrix().transpose() *
                          (x1.translation() - x0.translation());
        f = Factor::BearingRange(0, 1, std::atan2(d.y(), d.x()) + 0.02,
                                 d.norm() - 0.1, kNoise2);
        break;
      }
      default:  // factors on SE(3) poses: factor3_linearization_test.cpp
        FAIL() << FactorTypeName(type);
    }
    // The model's corrections, where the type takes them, are part of e.
    if (FactorTakesScale(type)) f.scale = 1.07;
    if (FactorTakesBias(type)) f.bias = -0.3;
    const bool binary = f.arity() == 2;
    Matrix3 J0, J1;
    FactorError(f, x0, binary ? &x1 : nullptr, &J0, binary ? &J1 : nullptr);
    const Matrix3 numeric0 = NumericJacobian<3>(
        [&](const SE2& y) { return FactorError(f, y, binary ? &x1 : nullptr); },
        x0);
    EXPECT_TRUE(J0.isApprox(numeric0, kTol))
        << FactorTypeName(type) << " " << k << "\n"
        << J0 << "\n"
        << numeric0;
    if (binary) {
      const Matrix3 numeric1 = NumericJacobian<3>(
          [&](const SE2& y) { return FactorError(f, x0, &y); }, x1);
      EXPECT_TRUE(J1.isApprox(numeric1, kTol)) << FactorTypeName(type) << k;
    }
  }
}

std::vector<FactorType> TypesOnSe2Poses() {
  std::vector<FactorType> out;
  for (FactorType type : kAllFactorTypes) {
    if (!FactorIs3d(type)) out.push_back(type);
  }
  return out;
}

INSTANTIATE_TEST_SUITE_P(AllTypes, FactorJacobianTest,
                         ::testing::ValuesIn(TypesOnSe2Poses()),
                         [](const auto& info) {
                           return std::string(FactorTypeName(info.param));
                         });

// A prior with a full covariance: its whitened cost is the Mahalanobis
// distance of Log(z⁻¹x) under Σ, and its Jacobian (through U) matches
// central differences.
TEST(Factor, FullCovariancePriorWhitensByTheCholeskyFactor) {
  Matrix3 A;
  A << 0.3, 0.1, -0.2, 0.0, 0.2, 0.05, 0.1, -0.1, 0.15;
  const Matrix3 covariance = A * A.transpose() + 0.01 * Matrix3::Identity();
  const SE2 z(1.0, -2.0, 0.4);
  const Factor f = Factor::Prior(3, z, covariance);
  EXPECT_FALSE(f.PriorShear().isIdentity());
  for (const SE2& x : RandomPoses(10, 4)) {
    const SE2 y = z.Retract(0.3 * z.LocalCoordinates(x).normalized());
    const Vector3 e = z.LocalCoordinates(y);
    const double expected = e.dot(covariance.inverse() * e);
    EXPECT_NEAR(f.noise.SquaredMahalanobis(FactorError(f, y, nullptr)),
                expected, 1e-9 * std::max(1.0, expected));
    Matrix3 J;
    FactorError(f, y, nullptr, &J);
    const Matrix3 numeric = NumericJacobian<3>(
        [&](const SE2& p) { return FactorError(f, p, nullptr); }, y);
    EXPECT_TRUE(J.isApprox(numeric, kTol)) << J << "\n" << numeric;
  }
  // A diagonal covariance gives the plain prior.
  const Factor diagonal = Factor::Prior(
      0, z, Vector3(0.04, 0.09, 0.01).asDiagonal().toDenseMatrix());
  EXPECT_TRUE(diagonal.PriorShear().isIdentity());
  EXPECT_TRUE(
      diagonal.noise.sigmas().head<3>().isApprox(Vector3(0.2, 0.3, 0.1)));
  Matrix3 bad = covariance;
  bad(0, 0) = -1.0;
  EXPECT_THROW(Factor::Prior(0, z, bad), InvalidArgumentError);
  bad = covariance;
  bad(0, 1) += 0.1;
  EXPECT_THROW(Factor::Prior(0, z, bad), InvalidArgumentError);
}

TEST(FactorType, NamesRoundTrip) {
  for (FactorType t : kAllFactorTypes) {
    EXPECT_EQ(ParseFactorType(FactorTypeName(t)), t);
  }
  EXPECT_FALSE(ParseFactorType("lidar").has_value());
}

TEST(ObservationModel, AppliesOnlyTheTypesItNames) {
  ObservationModel model;
  model.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d(1, 2, 3)));
  FactorGraph graph;
  graph.Add(Factor::Odom(0, 1, SE2(), kNoise3));
  graph.Add(Factor::Prior(0, SE2(), kNoise3));
  model.Apply(graph);
  EXPECT_EQ(graph[0].noise.sigmas().head<3>(), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(graph[1].noise.sigmas(), kNoise3.sigmas());
  EXPECT_TRUE(model.Has(FactorType::kOdom));
  EXPECT_FALSE(model.Has(FactorType::kGps));
  EXPECT_THROW(model.Get(FactorType::kGps), NotFoundError);
  EXPECT_THROW(model.Set(FactorType::kGpsXy, kNoise3), InvalidArgumentError);
}

TEST(ObservationModel, EvaluatesBiasScaleAndKernelIntoFactors) {
  ObservationModel model;
  model.Set(FactorType::kRange, kNoise1);
  model.SetBias(FactorType::kRange, 2.8);
  model.SetRobust(FactorType::kRange,
                  RobustKernel::Make(RobustKind::kHuber, 1.5));
  model.Set(FactorType::kOdom, kNoise3);
  model.SetScale(FactorType::kOdom, 1.02);
  FactorGraph graph;
  graph.Add(Factor::Range(0, 1, Vector2::Zero(), 4.0, kNoise1));
  graph.Add(Factor::Odom(0, 1, SE2(), kNoise3));
  graph[1].bias = 9.0;  // left from an earlier model: reset
  model.Apply(graph);
  EXPECT_EQ(graph[0].bias, 2.8);
  EXPECT_EQ(graph[0].scale, 1.0);
  EXPECT_EQ(graph[0].robust(), RobustKernel::Make(RobustKind::kHuber, 1.5));
  EXPECT_EQ(graph[1].scale, 1.02);
  EXPECT_EQ(graph[1].bias, 0.0);
  EXPECT_FALSE(graph[1].robust().enabled());

  ObservationModel copy = model;
  EXPECT_TRUE(copy == model);
  copy.SetBias(FactorType::kRange, 2.9);
  EXPECT_FALSE(copy == model);

  // Corrections only where the type takes them, and finite.
  EXPECT_THROW(model.SetBias(FactorType::kOdom, 1.0), InvalidArgumentError);
  EXPECT_THROW(model.SetScale(FactorType::kRange, 1.0), InvalidArgumentError);
  EXPECT_THROW(model.SetScale(FactorType::kOdom, 0.0), InvalidArgumentError);
  EXPECT_THROW(model.SetBias(FactorType::kRange, NAN), InvalidArgumentError);
  EXPECT_THROW(model.SetRobust(FactorType::kRange,
                               RobustKernel{RobustKind::kTukey, -1.0}),
               InvalidArgumentError);
}

}  // namespace
}  // namespace sigmad
