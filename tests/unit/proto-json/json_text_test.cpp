#include "sigmad/proto/json_text.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "sigmad/proto/dispatcher.h"

namespace sigmad {
namespace {

using nlohmann::json;

void ExpectAsDumpLine(double x) {
  std::string text;
  AppendJsonDouble(text, x);
  EXPECT_EQ(text, DumpLine(x)) << std::bit_cast<std::uint64_t>(x);
}

TEST(JsonTextTest, DoublesAreWrittenAsDumpLineWritesThem) {
  using limits = std::numeric_limits<double>;
  for (double x : {0.0,
                   -0.0,
                   1.0,
                   -1.0,
                   41.0,
                   0.1,
                   2.5,
                   1e-4,
                   1e-5,
                   1e-6,
                   123456789012345.0,
                   1234567890123456.0,
                   1e15,
                   1e16,
                   1e17,
                   1.2345678901234568e+29,
                   3.141592653589793,
                   limits::max(),
                   limits::lowest(),
                   limits::min(),
                   limits::denorm_min(),
                   limits::epsilon(),
                   limits::infinity(),
                   -limits::infinity(),
                   limits::quiet_NaN()}) {
    ExpectAsDumpLine(x);
  }
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uniform(-100.0, 100.0);
  std::uniform_int_distribution<int> exponent(-30, 30);
  for (int i = 0; i < 20000; ++i) {
    ExpectAsDumpLine(std::bit_cast<double>(rng()));  // any bits at all
    ExpectAsDumpLine(uniform(rng) * std::pow(10.0, exponent(rng)));
    ExpectAsDumpLine(static_cast<double>(static_cast<int>(uniform(rng))));
  }
}

TEST(JsonTextTest, IntegersAreWrittenAsDumpLineWritesThem) {
  const auto text = [](auto value) {
    std::string out;
    AppendJsonInteger(out, value);
    return out;
  };
  for (std::uint64_t v : {std::uint64_t{0}, std::uint64_t{7},
                          std::numeric_limits<std::uint64_t>::max()}) {
    EXPECT_EQ(text(v), DumpLine(v));
  }
  for (int v : {0, -1, 42, std::numeric_limits<int>::min(),
                std::numeric_limits<int>::max()}) {
    EXPECT_EQ(text(v), DumpLine(v));
  }
  EXPECT_EQ(text(std::size_t{123456789}), DumpLine(std::size_t{123456789}));
}

}  // namespace
}  // namespace sigmad
