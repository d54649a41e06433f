// The fast reading of session.update frames (update_frame.h) against the
// strict path, frame by frame: whatever the reader takes, the dispatcher's
// DOM, envelope checks and ParseSessionUpdateParams read to the same id and
// the same params, bit for bit (SameUpdate).
#include "sigmad/proto/update_frame.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "compact_update.h"
#include "sigmad/proto/dispatcher.h"
#include "sigmad/proto/messages.h"
#include "update_frames.h"

namespace sigmad::server {
namespace {

using nlohmann::json;

// What the strict path makes of a frame.
struct Strict {
  bool handled = false;  // reached session.update's handler and parsed
  json id;
  SessionUpdateParams params;
  std::string reply;
};

Strict ReadStrictly(std::string_view frame) {
  Strict out;
  Dispatcher dispatcher;
  dispatcher.Register(
      "session.update",
      [&](const json& params, const std::shared_ptr<ConnectionState>&,
          Responder r) {
        out.params = ParseSessionUpdateParams(params);
        out.handled = !r.notification();
        out.id = r.id();
        r.Result(nullptr);
      });
  dispatcher.HandleFrame(frame, std::make_shared<ConnectionState>(),
                         [&](std::string line) { out.reply = line; });
  return out;
}

// Fails the test if the reader took `frame` and the strict path reads it
// otherwise; returns whether the reader took it.
bool ExpectSameReading(const std::string& frame) {
  const std::optional<UpdateFrame> fast =
      ReadUpdateFrame(frame, kDefaultMaxDepth);
  if (!fast) return false;
  const Strict strict = ReadStrictly(frame);
  EXPECT_TRUE(strict.handled) << frame << "\nstrict: " << strict.reply;
  if (!strict.handled) return true;
  EXPECT_EQ(fast->id, strict.id) << frame;
  EXPECT_EQ(fast->id.type(), strict.id.type()) << frame;
  EXPECT_EQ(fast->id.dump(), strict.id.dump()) << frame;
  EXPECT_TRUE(SameUpdate(fast->params, strict.params)) << frame;
  return true;
}

TEST(UpdateFrameTest, TakesTheStreamsOfClientsAndReadsThemAsTheStrictPath) {
  const std::vector<std::string> frames = test_util::UpdateStream("s-1", 80, 3);
  ASSERT_GT(frames.size(), 30u);
  for (const std::string& frame : frames) {
    EXPECT_TRUE(ExpectSameReading(frame)) << "not taken: " << frame;
  }
}

TEST(UpdateFrameTest, EdgeFramesTakenAreReadAsTheStrictPath) {
  int taken = 0;
  const std::vector<std::string> frames = test_util::EdgeFrames();
  for (const std::string& frame : frames) taken += ExpectSameReading(frame);
  // Both kinds are there: the plain valid ones are taken, the rest not.
  EXPECT_GT(taken, 20);
  EXPECT_LT(taken, static_cast<int>(frames.size()) - 60);
}

TEST(UpdateFrameTest, MutatedFramesTakenAreReadAsTheStrictPath) {
  std::vector<std::string> seeds = test_util::UpdateStream("s-1", 12, 5);
  for (const std::string& edge : test_util::EdgeFrames()) {
    if (ReadUpdateFrame(edge, kDefaultMaxDepth)) seeds.push_back(edge);
  }
  int taken = 0;
  for (const std::string& frame : test_util::MutatedFrames(seeds, 20000, 11)) {
    taken += ExpectSameReading(frame);
  }
  EXPECT_GT(taken, 1000) << "mutations the reader takes are compared too";
}

TEST(UpdateFrameTest, DeclinesWhatItDoesNotReadPlainly) {
  const std::string head =
      R"({"jsonrpc":"2.0","id":1,"method":"session.update","params":)";
  for (
      const std::string params :
      {R"({"session":"s-\u0031"})", R"({"session":"s-1","session":"s-2"})",
       R"({"session":"s-1","poses":[{"key":0,"gt":[1,2,1e400]}]})",
       R"({"session":"s-1","poses":[{"key":0,"gt":[1,2,12345678901234567890]}]})",
       R"({"session":"s-1","poses":[{"key":0}],"factors":[{"type":"gps","keys":[0],"z":[1,2,3],"features":{"hdop":1}}]})",
       R"({"session":"s-1","poses":[{"key":0},{"key":2}]})"}) {
    EXPECT_FALSE(ReadUpdateFrame(head + params + "}", kDefaultMaxDepth))
        << params;
  }
  // The common shape nests 5 deep: under a lower limit the strict path
  // says why.
  const std::string frame =
      head + R"({"session":"s-1","poses":[{"key":0,"gt":[1,2,3]}]})" + "}";
  EXPECT_TRUE(ReadUpdateFrame(frame, kUpdateFrameDepth));
  EXPECT_FALSE(ReadUpdateFrame(frame, kUpdateFrameDepth - 1));
}

}  // namespace
}  // namespace sigmad::server
