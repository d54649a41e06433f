#include "sigmad/graph/noise_model.h"

#include <gtest/gtest.h>

#include <limits>

#include "sigmad/error.h"

namespace sigmad {
namespace {

TEST(DiagonalNoise, WhitensByInverseSigmas) {
  const DiagonalNoise n(Eigen::Vector3d(0.5, 2.0, 0.1));
  EXPECT_EQ(n.dim(), 3);
  const Eigen::Vector3d w = n.Whiten({1.0, 1.0, 1.0});
  EXPECT_DOUBLE_EQ(w.x(), 2.0);
  EXPECT_DOUBLE_EQ(w.y(), 0.5);
  EXPECT_DOUBLE_EQ(w.z(), 10.0);
  EXPECT_DOUBLE_EQ(n.SquaredMahalanobis({1.0, 0.0, 0.0}), 4.0);
}

TEST(DiagonalNoise, TwoDimensionalPadsWithZeroWeight) {
  const DiagonalNoise n(Eigen::Vector2d(2.0, 4.0));
  EXPECT_EQ(n.dim(), 2);
  EXPECT_DOUBLE_EQ(n.SquaredMahalanobis({2.0, 4.0, 100.0}), 2.0);
  EXPECT_EQ(n.SigmasVector().size(), 2);
}

TEST(DiagonalNoise, RejectsBadSigmas) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const Eigen::Vector3d& bad :
       {Eigen::Vector3d(0.0, 1.0, 1.0), Eigen::Vector3d(1.0, -1.0, 1.0),
        Eigen::Vector3d(1.0, 1.0, inf), Eigen::Vector3d(nan, 1.0, 1.0)}) {
    EXPECT_FALSE(DiagonalNoise::Validate(bad).empty());
    EXPECT_THROW(DiagonalNoise{bad}, InvalidArgumentError);
  }
  EXPECT_THROW(DiagonalNoise(Eigen::VectorXd::Ones(7)), InvalidArgumentError);
  EXPECT_EQ(DiagonalNoise(Eigen::VectorXd::Ones(6)).dim(), 6);
  EXPECT_THROW(DiagonalNoise(Eigen::VectorXd(0)), InvalidArgumentError);
  EXPECT_EQ(DiagonalNoise(Eigen::VectorXd::Constant(1, 2.0)).dim(), 1);
  EXPECT_TRUE(DiagonalNoise::Validate(Eigen::Vector3d(1, 2, 3)).empty());
}

TEST(DiagonalNoise, ValidateNamesTheComponent) {
  const std::string message =
      DiagonalNoise::Validate(Eigen::Vector3d(1.0, 1.0, -2.0));
  EXPECT_NE(message.find("sigma 2"), std::string::npos) << message;
}

}  // namespace
}  // namespace sigmad
