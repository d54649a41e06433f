#include "sigmad/graph/factor_graph.h"

#include <gtest/gtest.h>

#include "sigmad/error.h"

namespace sigmad {
namespace {

TEST(FactorGraph, ErrorIsHalfSumOfSquaredMahalanobis) {
  FactorGraph g;
  const DiagonalNoise n(Eigen::Vector3d(0.5, 0.5, 1.0));
  g.Add(Factor::Prior(0, SE2(), n));
  g.Add(Factor::Odom(0, 1, SE2(1, 0, 0), n));
  Values v;
  v.Insert(0, SE2(0.5, 0, 0));  // prior error (0.5, 0, 0): 0.5²/0.25 = 1
  v.Insert(1, SE2(1.5, 0, 0));  // odom error 0
  EXPECT_NEAR(g.Error(v), 0.5, 1e-14);
}

TEST(FactorGraph, KeysAreUniqueAndSorted) {
  FactorGraph g;
  const DiagonalNoise n;
  g.Add(Factor::Odom(5, 2, SE2(), n));
  g.Add(Factor::Gps(2, SE2(), n));
  g.Add(Factor::Between(9, 5, SE2(), n));
  EXPECT_EQ(g.Keys(), (std::vector<Key>{2, 5, 9}));
}

TEST(FactorGraph, ErrorWithMissingValueThrows) {
  FactorGraph g;
  g.Add(Factor::Gps(3, SE2(), DiagonalNoise()));
  EXPECT_THROW(g.Error(Values()), NotFoundError);
}

// Every factor type joins SE(2) poses (bearing_range also a 2D point): a
// factor on an SE(3) pose or a 3D point is refused naming both.
TEST(FactorGraph, ErrorRefusesAFactorOnAVariableOfAnotherKind) {
  FactorGraph g;
  g.Add(Factor::Odom(0, 1, SE2(1, 0, 0), DiagonalNoise()));
  Values v;
  v.Insert(0, SE2());
  v.Insert(1, SE3());
  try {
    g.Error(v);
    FAIL() << "odometry to an SE(3) pose";
  } catch (const InvalidArgumentError& e) {
    EXPECT_NE(std::string(e.what()).find("odom factor on variable 1, a pose3"),
              std::string::npos)
        << e.what();
  }
  FactorGraph seen;
  seen.Add(
      Factor::BearingRange(0, 2, 0.1, 1.0, DiagonalNoise::Isotropic(2, 0.1)));
  v.InsertPoint(2, Vector3(1, 1, 1));
  EXPECT_THROW(seen.Error(v), InvalidArgumentError);
}

}  // namespace
}  // namespace sigmad
