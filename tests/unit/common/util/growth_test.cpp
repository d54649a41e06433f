// Growth by a quarter (issue 16): a vector grown with ReserveFor never holds
// more than a quarter (or 16 elements) past what it needs, and
// ResizeExactly takes the size asked for, where std::vector may double.
#include "sigmad/util/growth.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace sigmad {
namespace {

TEST(Growth, GrownCapacityKeepsWhatFitsAndElseGrowsByAQuarter) {
  EXPECT_EQ(GrownCapacity(10, 64), 64u);
  EXPECT_EQ(GrownCapacity(1, 0), 16u);
  EXPECT_EQ(GrownCapacity(1025, 1024), 1280u);
  EXPECT_EQ(GrownCapacity(5000, 1024), 5000u);  // more than a quarter asked
}

TEST(Growth, PushingOneAtATimeLeavesAtMostAQuarterUnused) {
  // (or 16 elements, while small)
  std::vector<std::uint64_t> v;
  std::size_t reallocations = 0;
  for (std::size_t n = 1; n <= 100000; ++n) {
    const std::size_t before = v.capacity();
    ReserveFor(v, 1);
    v.push_back(n);
    reallocations += v.capacity() != before;
    EXPECT_LE(v.capacity(), n + std::max<std::size_t>(16, n / 4)) << n;
  }
  // Geometric still: log(100000 / 16) / log(1.25) ≈ 40 steps.
  EXPECT_LT(reallocations, 50u);
}

TEST(Growth, ResizeExactlyTakesTheSizeAskedFor) {
  std::vector<int> v(1000);
  ResizeExactly(v, 1001, 7);
  EXPECT_EQ(v.capacity(), 1001u);
  EXPECT_EQ(v.back(), 7);
  ResizeExactly(v, 10);
  EXPECT_EQ(v.size(), 10u);
  EXPECT_EQ(v.capacity(), 1001u);  // a shrink keeps the capacity
}

}  // namespace
}  // namespace sigmad
