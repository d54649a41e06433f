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

}  // namespace
}  // namespace sigmad
