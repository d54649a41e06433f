#include "numbered_id.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <optional>
#include <string>

namespace sigmad::server {
namespace {

TEST(NumberedIdTest, ParsesThePrefixDashAndDigits) {
  EXPECT_EQ(ParseNumberedId("s-0", 's'), std::optional<std::uint64_t>(0));
  EXPECT_EQ(ParseNumberedId("s-12", 's'), std::optional<std::uint64_t>(12));
  EXPECT_EQ(ParseNumberedId("j-007", 'j'), std::optional<std::uint64_t>(7));
  const std::string largest = "s-" + std::string(19, '9');
  EXPECT_EQ(ParseNumberedId(largest, 's'),
            std::optional<std::uint64_t>(9999999999999999999ull));
}

TEST(NumberedIdTest, RejectsAnythingElse) {
  for (const char* id : {"", "s", "s-", "j-12", "S-12", "s12", "s_12", "s-1a",
                         "s--1", "s-+1", "s- 1", "s-12 ", "s-12.log"}) {
    EXPECT_FALSE(ParseNumberedId(id, 's')) << id;
  }
  // 20 digits could overflow 64 bits: refused rather than wrapped.
  EXPECT_FALSE(ParseNumberedId("s-" + std::string(20, '9'), 's'));
  EXPECT_FALSE(ParseNumberedId("s-" + std::string(20, '0'), 's'));
}

}  // namespace
}  // namespace sigmad::server
