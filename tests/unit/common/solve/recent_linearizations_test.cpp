#include "sigmad/solve/recent_linearizations.h"

#include <gtest/gtest.h>

namespace sigmad {
namespace {

constexpr std::uint32_t kN = RecentLinearizations::kCapacity;

LinearizedBlocks Blocks(double v) {
  LinearizedBlocks b;
  b.H00 = Matrix3::Constant(v);
  b.H01 = Matrix3::Constant(-v);
  b.H11 = Matrix3::Constant(2 * v);
  b.r0 = Vector3::Constant(3 * v);
  b.r1 = Vector3::Constant(4 * v);
  return b;
}

TEST(RecentLinearizations, FindsWhatWasStoredAndNothingElse) {
  RecentLinearizations cache;
  EXPECT_EQ(cache.Find(0), nullptr);
  cache.Store(3) = Blocks(3.0);
  ASSERT_NE(cache.Find(3), nullptr);
  EXPECT_EQ(cache.Find(3)->H11(1, 2), 6.0);
  EXPECT_EQ(cache.Find(3)->r1(0), 12.0);
  EXPECT_EQ(cache.Find(2), nullptr);
  // The factor one ring length later maps to the same entry but is not it.
  EXPECT_EQ(cache.Find(3 + kN), nullptr);
}

TEST(RecentLinearizations, KeepsTheNewestCapacityFactors) {
  RecentLinearizations cache;
  const std::uint32_t total = 3 * kN + 5;
  for (std::uint32_t f = 0; f < total; ++f) {
    cache.Store(f) = Blocks(static_cast<double>(f));
  }
  for (std::uint32_t f = 0; f < total; ++f) {
    const LinearizedBlocks* b = cache.Find(f);
    if (f + kN < total) {
      EXPECT_EQ(b, nullptr) << f;
    } else {
      ASSERT_NE(b, nullptr) << f;
      EXPECT_EQ(b->H00(0, 0), static_cast<double>(f));
    }
  }
  EXPECT_LE(cache.MemoryBytes(), 2 * kN * sizeof(LinearizedBlocks));
}

TEST(RecentLinearizations, InvalidateTruncateAndClearForget) {
  RecentLinearizations cache;
  for (std::uint32_t f = 0; f < 10; ++f) cache.Store(f) = Blocks(1.0);
  cache.Invalidate(4);
  cache.Invalidate(4 + kN);  // not cached: a no-op
  EXPECT_EQ(cache.Find(4), nullptr);
  EXPECT_NE(cache.Find(5), nullptr);
  cache.Truncate(7);
  EXPECT_NE(cache.Find(6), nullptr);
  EXPECT_EQ(cache.Find(7), nullptr);
  EXPECT_EQ(cache.Find(9), nullptr);
  cache.Clear();
  EXPECT_EQ(cache.Find(0), nullptr);
}

}  // namespace
}  // namespace sigmad
