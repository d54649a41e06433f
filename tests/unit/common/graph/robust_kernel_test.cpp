#include "sigmad/graph/robust_kernel.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sigmad/error.h"

namespace sigmad {
namespace {

constexpr RobustKind kKinds[] = {RobustKind::kNone, RobustKind::kHuber,
                                 RobustKind::kCauchy, RobustKind::kTukey};

TEST(RobustKernel, WeightIsTheCostsDerivativeOverR) {
  for (RobustKind kind : kKinds) {
    const RobustKernel k = RobustKernel::Make(kind, 1.3);
    for (double r = 0.05; r < 4.0; r += 0.173) {
      const double h = 1e-6;
      const double derivative = (k.Cost(r + h) - k.Cost(r - h)) / (2 * h);
      EXPECT_NEAR(k.Weight(r), derivative / r, 1e-7)
          << RobustKindName(kind) << " at r = " << r;
    }
  }
}

TEST(RobustKernel, QuadraticNearZeroAndNeverAboveIt) {
  for (RobustKind kind : kKinds) {
    const RobustKernel k = RobustKernel::Make(kind, 2.0);
    EXPECT_NEAR(k.Cost(1e-3), 0.5e-6, 1e-12) << RobustKindName(kind);
    EXPECT_NEAR(k.Weight(1e-3), 1.0, 1e-6) << RobustKindName(kind);
    for (double r = 0.0; r < 10.0; r += 0.37) {
      EXPECT_LE(k.Cost(r), 0.5 * r * r + 1e-15) << RobustKindName(kind);
    }
  }
  // The tails: Huber grows linearly, Cauchy logarithmically, Tukey stops.
  const RobustKernel huber = RobustKernel::Make(RobustKind::kHuber, 1.0);
  EXPECT_DOUBLE_EQ(huber.Cost(11.0) - huber.Cost(10.0), 1.0);
  const RobustKernel tukey = RobustKernel::Make(RobustKind::kTukey, 1.0);
  EXPECT_EQ(tukey.Cost(5.0), tukey.Cost(50.0));
  EXPECT_EQ(tukey.Weight(5.0), 0.0);
}

TEST(RobustKernel, NamesAndValidation) {
  for (RobustKind kind : kKinds) {
    EXPECT_EQ(ParseRobustKind(RobustKindName(kind)), kind);
  }
  EXPECT_FALSE(ParseRobustKind("welsch").has_value());
  EXPECT_TRUE(RobustKernel::None().Validate().empty());
  EXPECT_FALSE((RobustKernel{RobustKind::kHuber, 0.0}).Validate().empty());
  EXPECT_FALSE(
      (RobustKernel{RobustKind::kCauchy, INFINITY}).Validate().empty());
  EXPECT_THROW(RobustKernel::Make(RobustKind::kTukey, -2.0),
               InvalidArgumentError);
  EXPECT_EQ(RobustKernel::Make(RobustKind::kNone, 5.0).c, 0.0);
}

}  // namespace
}  // namespace sigmad
