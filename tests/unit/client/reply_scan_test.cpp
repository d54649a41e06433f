// ScanReply: a response's id and members read without a DOM, and every line
// it cannot vouch for left to the full parser.
#include "lib/reply_scan.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

namespace sigmad::client {
namespace {

TEST(ReplyScanTest, AResultAsTheServerWritesIt) {
  const std::optional<ReplyShape> shape = ScanReply(
      R"({"id":42,"jsonrpc":"2.0","result":{"estimate":[{"key":3,)"
      R"("pose":[1.5,-2e-3,0.1]}],"poses":4,"factors":7,"stats":{}}})");
  ASSERT_TRUE(shape);
  EXPECT_EQ(shape->id, 42u);
  EXPECT_TRUE(shape->has_result);
  EXPECT_FALSE(shape->has_error);
  EXPECT_FALSE(shape->has_method);
}

TEST(ReplyScanTest, MembersInAnyOrderWithSpacesAndACarriageReturn) {
  const std::optional<ReplyShape> shape =
      ScanReply(" { \"result\" : [ ] , \"id\" : 18446744073709551615 }\r");
  ASSERT_TRUE(shape);
  EXPECT_EQ(shape->id, 18446744073709551615u);
  EXPECT_TRUE(shape->has_result);
}

TEST(ReplyScanTest, AnErrorANotificationAndIdsThatAreNotUnsigned) {
  const auto error = ScanReply(
      R"({"id":7,"error":{"code":-32001,"message":"no session 's-9'"}})");
  ASSERT_TRUE(error);
  EXPECT_EQ(error->id, 7u);
  EXPECT_TRUE(error->has_error);
  EXPECT_FALSE(error->has_result);
  const auto note =
      ScanReply(R"({"jsonrpc":"2.0","method":"job.progress","params":{}})");
  ASSERT_TRUE(note);
  EXPECT_TRUE(note->has_method);
  EXPECT_FALSE(note->id);
  for (const char* id :
       {"null", "-1", "1.0", "1e3", "\"7\"", "99999999999999999999"}) {
    const auto shape =
        ScanReply(std::string(R"({"id":)") + id + R"(,"result":1})");
    ASSERT_TRUE(shape) << id;
    EXPECT_FALSE(shape->id) << id;
  }
}

TEST(ReplyScanTest, BracketsAndQuotesInsideStringsDoNotCount) {
  const auto shape = ScanReply(
      R"({"result":{"name":"a}\"]{[","tags":["x\\"]},"id":3,"error":null})");
  ASSERT_TRUE(shape);
  EXPECT_EQ(shape->id, 3u);
  EXPECT_TRUE(shape->has_result);
  EXPECT_TRUE(shape->has_error);
}

TEST(ReplyScanTest, WhatItCannotVouchForIsLeftToTheParser) {
  for (const char* line : {
           "",
           "[{\"id\":1,\"result\":1}]",             // a batch
           "{\"id\":1,\"result\":[1,2}",            // mismatched
           "{\"id\":1,\"result\":{\"a\":1}",        // unclosed
           "{\"id\":1,\"result\":1} x",             // trailing text
           "{\"id\":1,\"result\":\"open}",          // unterminated string
           "{\"id\":1,\"result\":}",                // no value
           "{\"id\":1 \"result\":1}",               // no comma
           "{\"\\u0069d\":1,\"result\":1}",         // an escaped name
           "{\"id\":1,\"id\":2,\"result\":1}",      // a repeated member
           "{\"id\":1,\"result\":1,\"result\":2}",  // likewise
           "\"a string\"",
       }) {
    EXPECT_FALSE(ScanReply(line)) << line;
  }
  std::string deep = R"({"id":1,"result":)";
  for (int i = 0; i < 65; ++i) deep += '[';
  for (int i = 0; i < 65; ++i) deep += ']';
  EXPECT_FALSE(ScanReply(deep + "}"));
  const auto empty = ScanReply("{}");
  ASSERT_TRUE(empty);
  EXPECT_FALSE(empty->id);
  EXPECT_FALSE(empty->has_result);
}

TEST(ReplyScanTest, AgreesWithTheParserOnWhatTheServerSends) {
  const nlohmann::json reply = {
      {"jsonrpc", "2.0"},
      {"id", 12345},
      {"result",
       {{"estimate", {{{"key", 0}, {"pose", {0.25, -1e-300, 3.14159}}}}},
        {"note", "quote \" backslash \\ brace } bracket ]"},
        {"stats", {{"update_us", 41}}}}}};
  const auto shape = ScanReply(reply.dump());
  ASSERT_TRUE(shape);
  EXPECT_EQ(shape->id, reply["id"].get<std::uint64_t>());
  EXPECT_TRUE(shape->has_result);
  EXPECT_FALSE(shape->has_error);
}

}  // namespace
}  // namespace sigmad::client
