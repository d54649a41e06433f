#include "sigmad/proto/json_limits.h"

#include <gtest/gtest.h>

#include <string>

#include "sigmad/proto/rpc_error.h"

namespace sigmad {
namespace {

using nlohmann::json;

// The parse error's message, or "" if the frame parsed.
std::string ParseFailure(std::string_view frame, int max_depth = 64) {
  try {
    ParseFrame(frame, max_depth);
  } catch (const RpcError& e) {
    EXPECT_EQ(e.code(), RpcErrorCode::kParseError);
    return e.what();
  }
  return "";
}

std::string Nested(int depth, char open, char close) {
  return std::string(static_cast<std::size_t>(depth), open) +
         std::string(static_cast<std::size_t>(depth), close);
}

std::string NestedObjects(int depth) {
  std::string text;
  for (int i = 0; i < depth; ++i) text += "{\"a\":";
  text += "1";
  text += std::string(static_cast<std::size_t>(depth), '}');
  return text;
}

TEST(ParseFrameTest, ParsesValues) {
  EXPECT_EQ(ParseFrame(R"({"a":[1,2.5,"x"]})"), json({{"a", {1, 2.5, "x"}}}));
  EXPECT_EQ(ParseFrame("  7 "), json(7));
  EXPECT_EQ(ParseFrame("\"\\u00e9\xc3\xa9\""), json("\xc3\xa9\xc3\xa9"));
}

TEST(ParseFrameTest, DepthAtTheLimitParses) {
  EXPECT_EQ(ParseFailure(Nested(64, '[', ']')), "");
  EXPECT_EQ(ParseFailure(NestedObjects(64)), "");
  EXPECT_EQ(ParseFailure(Nested(3, '[', ']'), 3), "");
}

TEST(ParseFrameTest, DepthOverTheLimitIsRejected) {
  EXPECT_NE(ParseFailure(Nested(65, '[', ']')).find("nested deeper than 64"),
            std::string::npos);
  EXPECT_NE(ParseFailure(NestedObjects(65)).find("deeper"), std::string::npos);
  EXPECT_NE(ParseFailure(Nested(4, '[', ']'), 3).find("at byte 3"),
            std::string::npos);
}

TEST(ParseFrameTest, VeryDeepInputDoesNotCrash) {
  // Never built: nlohmann would recurse 100000 levels to destroy it.
  EXPECT_NE(ParseFailure(std::string(100000, '[')), "");
  EXPECT_NE(ParseFailure(Nested(100000, '[', ']')), "");
  EXPECT_NE(ParseFailure(Nested(100000, '{', '}')), "");
}

TEST(ParseFrameTest, BracketsInsideStringsDoNotCount) {
  const std::string deep_text = "\"" + std::string(1000, '[') + "\\\"{\"";
  EXPECT_EQ(ParseFailure("[" + deep_text + "]"), "");
}

TEST(ParseFrameTest, RejectsNulBytes) {
  EXPECT_NE(ParseFailure(std::string("{\"a\":\"x\0y\"}", 11)).find("NUL"),
            std::string::npos);
  EXPECT_NE(ParseFailure(std::string("1\0", 2)).find("NUL"), std::string::npos);
  // An escaped NUL is a JSON character, not a NUL byte of the frame.
  EXPECT_EQ(ParseFailure("\"a\\u0000b\""), "");
}

TEST(ParseFrameTest, RejectsInvalidUtf8) {
  for (const char* bad : {
           "\"\xff\"",              // never valid
           "\"\xc3\"",              // truncated
           "\"\xc0\xaf\"",          // overlong '/'
           "\"\xe0\x80\xaf\"",      // overlong
           "\"\xed\xa0\x80\"",      // UTF-16 surrogate
           "\"\xf4\x90\x80\x80\"",  // above U+10FFFF
           "\"\x80\"",              // continuation byte alone
       }) {
    EXPECT_NE(ParseFailure(bad).find("invalid UTF-8"), std::string::npos)
        << bad;
  }
  EXPECT_EQ(ParseFailure("\"\xf0\x9f\x98\x80 \xe2\x82\xac\""), "");
}

TEST(ParseFrameTest, RejectsMalformedJson) {
  for (const char* bad : {"", " ", "{", "[1,]", "{\"a\"}", "1 2", "nul",
                          "\"\\ud800\"", "]]]]", "{\"a\":1}}", "'a'"}) {
    EXPECT_NE(ParseFailure(bad), "") << bad;
  }
}

TEST(ParseFrameTest, RejectsNumbersTooLargeForADoubleAtTheirByte) {
  // Once every overflow was reported "at byte 0".
  const std::string one = ParseFailure(R"({"a":1e999})");
  EXPECT_NE(one.find("out of range"), std::string::npos) << one;
  EXPECT_NE(one.find("at byte 5"), std::string::npos) << one;
  // The same text inside a string, or as part of a longer number, is not it.
  const std::string two = ParseFailure(R"({"s":"-1e400","z":[1,-1e400]})");
  EXPECT_NE(two.find("at byte 21"), std::string::npos) << two;
}

TEST(ValidateUtf8Test, NamesTheByte) {
  EXPECT_EQ(ValidateUtf8("ab\xc3\xa9"), "");
  EXPECT_EQ(ValidateUtf8("ab\xc3"), "invalid UTF-8 at byte 2");
}

}  // namespace
}  // namespace sigmad
