#include "sigmad/data/random.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <vector>

namespace sigmad {
namespace {

std::vector<std::uint64_t> Draw(Rng rng, int n) {
  std::vector<std::uint64_t> out;
  for (int i = 0; i < n; ++i) out.push_back(rng.Next());
  return out;
}

// Reference outputs from an independent implementation of splitmix64 +
// xoshiro256** (Python big integers, masked to 64 bits). Pinning them makes
// every platform and standard library produce the same datasets.
TEST(RngTest, MatchesReferenceXoshiro256StarStar) {
  // splitmix64 from 0 gives the state e220a8397b1dcdaf 6e789e6aa1b965f4
  // 06c45d188009454f f88bb8a8724c81ec, the published splitmix64 outputs.
  Rng zero(0);
  EXPECT_EQ(zero.Next(), 0x99ec5f36cb75f2b4ULL);
  EXPECT_EQ(zero.Next(), 0xbf6e1f784956452aULL);
  EXPECT_EQ(zero.Next(), 0x1a5f849d4933e6e0ULL);
  EXPECT_EQ(zero.Next(), 0x6aa594f1262d2d2cULL);

  Rng answer(42);
  EXPECT_EQ(answer.Next(), 0x15780b2e0c2ec716ULL);
  EXPECT_EQ(answer.Next(), 0x6104d9866d113a7eULL);
  EXPECT_EQ(answer.Next(), 0xae17533239e499a1ULL);
}

TEST(RngTest, ForStreamMatchesReference) {
  Rng rng = Rng::ForStream(7, 3, 1);
  EXPECT_EQ(rng.Next(), 0x9e115118a09db26fULL);
  EXPECT_EQ(rng.Next(), 0xa68db400ed5c2e0bULL);
}

TEST(RngTest, SameSeedSameSequence) {
  EXPECT_EQ(Draw(Rng(123), 1000), Draw(Rng(123), 1000));
  EXPECT_EQ(Draw(Rng::ForStream(5, 2, 1), 1000),
            Draw(Rng::ForStream(5, 2, 1), 1000));
  Rng a(99), b(99);
  for (int i = 0; i < 1000; ++i) {
    // Interleaved calls, so the cached second normal is exercised too.
    ASSERT_EQ(a.Normal(), b.Normal());
    ASSERT_EQ(a.Uniform(), b.Uniform());
    ASSERT_EQ(a.Normal(), b.Normal());
  }
}

TEST(RngTest, CopiesContinueIdentically) {
  Rng a(8);
  a.Normal();  // leaves a cached value behind
  Rng b = a;
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a.Normal(), b.Normal());
}

TEST(RngTest, DifferentSeedsAndStreamsDiffer) {
  // No 64-bit value is shared between the first 1000 outputs of any two of
  // these generators (a shared value would be a 1-in-10^13 coincidence, so
  // this also catches streams that are shifted copies of each other).
  const std::vector<std::vector<std::uint64_t>> streams = {
      Draw(Rng(1), 1000),
      Draw(Rng(2), 1000),
      Draw(Rng::ForStream(1, 0, 0), 1000),
      Draw(Rng::ForStream(1, 1, 0), 1000),
      Draw(Rng::ForStream(1, 0, 1), 1000),
      Draw(Rng::ForStream(1, 1, 1), 1000),
      Draw(Rng::ForStream(2, 0, 0), 1000),
      Draw(Rng::ForStream(0, 1, 0), 1000),
      Draw(Rng::ForStream(0, 0, 1), 1000),
  };
  std::set<std::uint64_t> seen;
  std::size_t total = 0;
  for (const auto& s : streams) {
    seen.insert(s.begin(), s.end());
    total += s.size();
  }
  EXPECT_EQ(seen.size(), total);
}

TEST(RngTest, UniformInUnitIntervalWithMeanOneHalf) {
  Rng rng(2024);
  constexpr int kN = 1'000'000;
  double sum = 0.0;
  double sum_sq = 0.0;
  double min = 1.0, max = 0.0;
  for (int i = 0; i < kN; ++i) {
    const double u = rng.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum_sq += u * u;
    min = std::min(min, u);
    max = std::max(max, u);
  }
  // Standard error of the mean is 1/sqrt(12 N) ≈ 2.9e-4: allow ~7 of them.
  EXPECT_NEAR(sum / kN, 0.5, 2e-3);
  // E[u²] = 1/3 with standard error ≈ 3e-4.
  EXPECT_NEAR(sum_sq / kN, 1.0 / 3.0, 2e-3);
  EXPECT_LT(min, 1e-4);
  EXPECT_GT(max, 1.0 - 1e-4);
}

TEST(RngTest, UniformRange) {
  Rng rng(5);
  for (int i = 0; i < 10000; ++i) {
    const double u = rng.Uniform(-3.0, 2.0);
    ASSERT_GE(u, -3.0);
    ASSERT_LT(u, 2.0);
  }
}

TEST(RngTest, NormalMomentsWithFixedSeed) {
  Rng rng(31337);
  constexpr int kN = 1'000'000;
  double sum = 0.0, sum_sq = 0.0, sum_4 = 0.0;
  int within_one = 0;
  for (int i = 0; i < kN; ++i) {
    const double z = rng.Normal();
    ASSERT_TRUE(std::isfinite(z));
    sum += z;
    sum_sq += z * z;
    sum_4 += z * z * z * z;
    within_one += std::abs(z) < 1.0;
  }
  const double mean = sum / kN;
  const double variance = sum_sq / kN - mean * mean;
  // Standard errors for N = 1e6: mean 1e-3, variance sqrt(2/N) ≈ 1.4e-3,
  // fourth moment sqrt(96/N) ≈ 1e-2, P(|z| < 1) ≈ 4.7e-4. Tolerances are
  // about 5 standard errors (the seed is fixed, so this never flakes).
  EXPECT_NEAR(mean, 0.0, 5e-3);
  EXPECT_NEAR(variance, 1.0, 7e-3);
  EXPECT_NEAR(sum_4 / kN, 3.0, 5e-2);
  EXPECT_NEAR(static_cast<double>(within_one) / kN, 0.682689, 2.5e-3);
}

TEST(RngTest, NormalPairsAreUncorrelated) {
  Rng rng(77);
  constexpr int kN = 200'000;
  double sum_xy = 0.0;
  for (int i = 0; i < kN; ++i) {
    const double x = rng.Normal();  // first of a pair
    const double y = rng.Normal();  // the cached second
    sum_xy += x * y;
  }
  // E[xy] = 0 with standard error 1/sqrt(N) ≈ 2.2e-3.
  EXPECT_NEAR(sum_xy / kN, 0.0, 1.2e-2);
}

}  // namespace
}  // namespace sigmad
