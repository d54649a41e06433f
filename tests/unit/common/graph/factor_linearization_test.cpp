#include "sigmad/graph/factor_linearization.h"

#include <gtest/gtest.h>

#include "../testing/numerical_derivative.h"

namespace sigmad {
namespace {

using testing::NumericJacobian;

// Factors with errors from small to far in the tails of every kernel.
std::vector<Factor> Factors() {
  const DiagonalNoise one(Eigen::VectorXd::Constant(1, 0.4));
  const DiagonalNoise three(Eigen::Vector3d(0.1, 0.2, 0.05));
  std::vector<Factor> out;
  for (double range : {5.2, 6.0, 9.5}) {
    out.push_back(Factor::Range(0, 1, Vector2(4.0, -1.0), range, one));
    out.back().bias = 0.4;
  }
  out.push_back(Factor::Odom(0, 1, SE2(1.0, 0.1, 0.2), three));
  out.back().scale = 0.97;
  out.push_back(Factor::Heading(0, 0.9, one));
  return out;
}

TEST(LinearizeFactor, GradientIsExactForEveryKernel) {
  const SE2 x0(0.5, 1.0, 0.7);
  const SE2 x1(1.4, 1.5, 0.95);
  for (RobustKind kind : {RobustKind::kNone, RobustKind::kHuber,
                          RobustKind::kCauchy, RobustKind::kTukey}) {
    for (Factor f : Factors()) {
      f.set_robust(RobustKernel::Make(kind, 2.0));
      const bool binary = f.arity() == 2;
      const SE2* other = binary ? &x1 : nullptr;
      const WhitenedFactor w = LinearizeFactor(f, x0, other);
      EXPECT_DOUBLE_EQ(w.cost, FactorCost(f, x0, other));
      // ∂ρ/∂x₀ as a 1×3 row, numerically.
      const Eigen::Matrix<double, 1, 3> g0 = NumericJacobian<1>(
          [&](const SE2& y) {
            return Eigen::Matrix<double, 1, 1>(FactorCost(f, y, other));
          },
          x0);
      EXPECT_TRUE((w.A0.transpose() * w.b).isApprox(g0.transpose(), 1e-6) ||
                  (g0.norm() < 1e-9 && (w.A0.transpose() * w.b).norm() < 1e-9))
          << RobustKindName(kind) << " " << FactorTypeName(f.type) << "\n"
          << (w.A0.transpose() * w.b).transpose() << "\n"
          << g0;
      if (binary) {
        const Eigen::Matrix<double, 1, 3> g1 = NumericJacobian<1>(
            [&](const SE2& y) {
              return Eigen::Matrix<double, 1, 1>(FactorCost(f, x0, &y));
            },
            x1);
        EXPECT_TRUE((w.A1.transpose() * w.b).isApprox(g1.transpose(), 1e-6))
            << RobustKindName(kind);
      }
    }
  }
}

TEST(LinearizeFactor, WithoutAKernelItIsPlainWhitening) {
  const Factor f = Factors()[3];
  const SE2 x0(0.5, 1.0, 0.7), x1(1.4, 1.5, 0.95);
  Matrix3 J0, J1;
  const Vector3 e = FactorError(f, x0, &x1, &J0, &J1);
  const WhitenedFactor w = LinearizeFactor(f, x0, &x1);
  const Vector3 inv = f.noise.inv_sigmas();
  EXPECT_EQ(w.b, inv.cwiseProduct(e));
  EXPECT_EQ(w.A0, inv.asDiagonal() * J0);
  EXPECT_EQ(w.A1, inv.asDiagonal() * J1);
  EXPECT_EQ(w.cost, 0.5 * f.noise.SquaredMahalanobis(e));
}

TEST(LinearizeFactor, TukeyDropsAnOutlierEntirely) {
  Factor f = Factors()[2];  // 9.5 m read, ~4.9 m true: far past c = 2σ
  f.set_robust(RobustKernel::Make(RobustKind::kTukey, 2.0));
  const WhitenedFactor w = LinearizeFactor(f, SE2(0.5, 1.0, 0.7), nullptr);
  EXPECT_EQ(w.A0, Matrix3::Zero());
  EXPECT_EQ(w.b, Vector3::Zero());
  EXPECT_DOUBLE_EQ(w.cost, 4.0 / 6.0);
}

}  // namespace
}  // namespace sigmad
