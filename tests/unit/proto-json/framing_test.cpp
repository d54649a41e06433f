#include "sigmad/proto/framing.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace sigmad {
namespace {

using Lines = std::vector<std::string>;

TEST(LineFramerTest, SplitsLinesAcrossFeeds) {
  LineFramer framer(100);
  Lines out;
  EXPECT_TRUE(framer.Feed("{\"a\":1}\n{\"b\"", &out));
  EXPECT_EQ(out, Lines({"{\"a\":1}"}));
  EXPECT_EQ(framer.buffered(), 4u);
  EXPECT_TRUE(framer.Feed(":2}\n\n[3]\n", &out));
  EXPECT_EQ(out, Lines({"{\"a\":1}", "{\"b\":2}", "", "[3]"}));
  EXPECT_EQ(framer.buffered(), 0u);
  EXPECT_FALSE(framer.overflowed());
}

TEST(LineFramerTest, ByteByByte) {
  LineFramer framer(100);
  Lines out;
  for (char c : std::string("ab\ncd\r\ne")) {
    ASSERT_TRUE(framer.Feed(std::string(1, c), &out));
  }
  EXPECT_EQ(out, Lines({"ab", "cd"}));
  EXPECT_EQ(framer.buffered(), 1u);
}

TEST(LineFramerTest, StripsOneTrailingCarriageReturn) {
  LineFramer framer(100);
  Lines out;
  EXPECT_TRUE(framer.Feed("a\r\nb\r\r\n\r\nc\rd\n", &out));
  EXPECT_EQ(out, Lines({"a", "b\r", "", "c\rd"}));
}

TEST(LineFramerTest, LineOfExactlyTheLimitPasses) {
  LineFramer framer(4);
  Lines out;
  EXPECT_TRUE(framer.Feed("abcd\n", &out));
  EXPECT_TRUE(framer.Feed("abcd\r\n", &out));
  EXPECT_TRUE(framer.Feed("ab", &out));
  EXPECT_TRUE(framer.Feed("cd\r", &out));  // the \r may still be stripped
  EXPECT_TRUE(framer.Feed("\n", &out));
  EXPECT_EQ(out, Lines({"abcd", "abcd", "abcd"}));
  EXPECT_FALSE(framer.overflowed());
}

TEST(LineFramerTest, CompleteLineOverTheLimitOverflows) {
  LineFramer framer(4);
  Lines out;
  EXPECT_FALSE(framer.Feed("ok\nabcde\nnext\n", &out));
  EXPECT_EQ(out, Lines({"ok"}));  // lines before the long one still count
  EXPECT_TRUE(framer.overflowed());
  EXPECT_EQ(framer.buffered(), 0u);
  EXPECT_FALSE(framer.Feed("x\n", &out));
  EXPECT_EQ(out.size(), 1u);
}

TEST(LineFramerTest, PartialLineOverTheLimitOverflowsEarly) {
  LineFramer framer(8);
  Lines out;
  EXPECT_TRUE(framer.Feed("12345678", &out));
  EXPECT_FALSE(framer.Feed("9", &out));  // no '\n' needed to know
  EXPECT_TRUE(framer.overflowed());
  EXPECT_EQ(framer.buffered(), 0u);
  EXPECT_TRUE(out.empty());
}

TEST(LineFramerTest, CarriageReturnPastTheLimitWithoutNewline) {
  LineFramer framer(2);
  Lines out;
  EXPECT_TRUE(framer.Feed("ab\r", &out));
  EXPECT_FALSE(framer.Feed("c", &out));  // "ab\rc" is 4 bytes
  EXPECT_TRUE(framer.overflowed());
}

TEST(LineFramerTest, LargeInputInOneFeed) {
  LineFramer framer(1 << 20);
  std::string bytes;
  for (int i = 0; i < 10000; ++i) bytes += std::to_string(i) + "\n";
  Lines out;
  EXPECT_TRUE(framer.Feed(bytes, &out));
  ASSERT_EQ(out.size(), 10000u);
  EXPECT_EQ(out[9999], "9999");
}

}  // namespace
}  // namespace sigmad
