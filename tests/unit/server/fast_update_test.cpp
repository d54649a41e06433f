// The fast path of session.update through a real Service: two services get
// the same frames, one with its fast path and one with the fast path
// removed (every frame through the DOM), and every reply must be the same
// bytes (but update_us, a time) and the sessions end the same.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <memory>
#include <mutex>
#include <regex>
#include <string>
#include <vector>

#include "service.h"
#include "sigmad/proto/dispatcher.h"
#include "temp_dir.h"
#include "update_frames.h"

namespace sigmad::server {
namespace {

using nlohmann::json;

// A service on a dispatcher whose frames are answered one at a time.
class Daemon {
 public:
  Daemon(const ServiceOptions& options, bool fast_path)
      : service_(std::make_unique<Service>(options)) {
    service_->Recover();
    service_->Register(dispatcher_);
    if (!fast_path) dispatcher_.SetFastPath(nullptr);
  }
  ~Daemon() { service_->Stop(); }

  // The reply line ("" for none), update_us masked.
  std::string Send(const std::string& frame) {
    auto box = std::make_shared<Box>();
    dispatcher_.HandleFrame(frame, connection_, [box](std::string line) {
      std::lock_guard<std::mutex> lock(box->mutex);
      box->line = std::move(line);
      box->done = true;
      box->cv.notify_all();
    });
    std::unique_lock<std::mutex> lock(box->mutex);
    if (!box->cv.wait_for(lock, std::chrono::seconds(60),
                          [&] { return box->done; })) {
      ADD_FAILURE() << "no reply to " << frame;
      return "";
    }
    static const std::regex kTime(R"("update_us":[-+.0-9eE]+)");
    return std::regex_replace(box->line, kTime, R"("update_us":0)");
  }

 private:
  struct Box {
    std::mutex mutex;
    std::condition_variable cv;
    std::string line;
    bool done = false;
  };
  Dispatcher dispatcher_;  // outlives the service
  std::unique_ptr<Service> service_;
  std::shared_ptr<ConnectionState> connection_ =
      std::make_shared<ConnectionState>();
};

std::string Frame(int id, const std::string& method, const json& params) {
  return json({{"jsonrpc", "2.0"},
               {"id", id},
               {"method", method},
               {"params", params}})
      .dump();
}

class FastUpdateTest : public ::testing::TestWithParam<bool> {
 protected:
  ServiceOptions Options(const std::string& name) {
    ServiceOptions options;
    options.compute_threads = 1;
    if (GetParam()) {
      options.store.dir = (dir_.path() / name).string();
    }
    return options;
  }

  // Sends every frame to both, expecting the same replies; returns how
  // many were answered with a result.
  int ExpectSameReplies(const std::vector<std::string>& frames) {
    int results = 0;
    for (const std::string& frame : frames) {
      const std::string fast_reply = fast_.Send(frame);
      const std::string strict_reply = strict_.Send(frame);
      EXPECT_EQ(fast_reply, strict_reply) << frame;
      results += fast_reply.find("\"result\"") != std::string::npos;
    }
    return results;
  }

  void CreateSessions() {
    json params = test_util::UpdateStreamSessionParams();
    for (const char* name : {"a", "b"}) {
      params["name"] = name;
      const std::string frame = Frame(1, "session.create", params);
      EXPECT_EQ(fast_.Send(frame), strict_.Send(frame));
    }
  }

  void ExpectSameSessions() {
    for (const char* id : {"s-1", "s-2"}) {
      for (const char* method : {"session.estimate", "session.info"}) {
        const std::string frame = Frame(9, method, {{"session", id}});
        EXPECT_EQ(fast_.Send(frame), strict_.Send(frame)) << method;
      }
    }
  }

  test_util::TempDir dir_;
  Daemon fast_{Options("fast"), true};
  Daemon strict_{Options("strict"), false};
};

TEST_P(FastUpdateTest, StreamsAndEdgeFramesAreAnsweredAsByTheStrictPath) {
  CreateSessions();
  std::vector<std::string> frames = test_util::UpdateStream("s-1", 2, 7);
  // Poses 0 and 1 are there for the edge frames, each answered alone.
  EXPECT_EQ(ExpectSameReplies(frames), static_cast<int>(frames.size()));
  const std::vector<std::string> edges = test_util::EdgeFrames();
  EXPECT_GT(ExpectSameReplies(edges), 0);
  ExpectSameReplies(test_util::UpdateStream("s-2", 120, 8));
  ExpectSameSessions();
}

TEST_P(FastUpdateTest, MutatedFramesAreAnsweredAsByTheStrictPath) {
  CreateSessions();
  const std::vector<std::string> stream = test_util::UpdateStream("s-1", 60, 9);
  const std::vector<std::string> head(stream.begin(),
                                      stream.begin() + stream.size() / 2);
  const std::vector<std::string> tail(stream.begin() + stream.size() / 2,
                                      stream.end());
  EXPECT_EQ(ExpectSameReplies(head), static_cast<int>(head.size()));
  // Mutations of the stream's later frames: most are refused, some
  // applied (to both).
  ExpectSameReplies(test_util::MutatedFrames(tail, 800, 13));
  ExpectSameSessions();
}

TEST(FastUpdateRegisterTest, ServiceTakesCommonFramesPastTheHandler) {
  ServiceOptions options;
  Service service(options);
  Dispatcher dispatcher;
  service.Register(dispatcher);
  // The handler the strict path would reach, replaced: it counts.
  int strict = 0;
  dispatcher.Register(
      "session.update",
      [&](const json&, const std::shared_ptr<ConnectionState>&, Responder r) {
        ++strict;
        r.Result("strict");
      });
  const auto send = [&](const std::string& frame) {
    std::string reply;
    dispatcher.HandleFrame(frame, std::make_shared<ConnectionState>(),
                           [&](std::string line) { reply = line; });
    return reply;
  };
  send(Frame(1, "session.create", test_util::UpdateStreamSessionParams()));
  const std::string update =
      R"({"jsonrpc":"2.0","id":2,"method":"session.update","params":)"
      R"({"session":"s-1","poses":[{"key":0}],"factors":[{"type":"prior",)"
      R"("keys":[0],"z":[1,2,0.5])";
  EXPECT_NE(send(update + "}]}}").find(R"("estimate":[{"key":0,"pose":[1.0,)"),
            std::string::npos);
  EXPECT_EQ(strict, 0);
  EXPECT_NE(send(update + R"(,"features":{"hdop":1}}]}})").find("strict"),
            std::string::npos);
  EXPECT_EQ(strict, 1);
  service.Stop();
}

INSTANTIATE_TEST_SUITE_P(InMemoryAndDurable, FastUpdateTest,
                         ::testing::Values(false, true), [](const auto& info) {
                           return info.param ? "Durable" : "InMemory";
                         });

}  // namespace
}  // namespace sigmad::server
