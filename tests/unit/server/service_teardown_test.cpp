// A service destroyed while it still owes replies: every frame's send
// callback must be let go of (answered, or dropped with -32603) by the time
// the service is gone, as the fuzz harness (tests/fuzz/) checks. Once it
// was not: the fuzzer's input tests/fuzz/regressions/
// crash-8ee3827683da576b0a87e0a135bbbe5c1d0c3117 (session.create,
// session.update, learn.start, job.subscribe, job.wait) failed now and
// then, when the compute pool was stopped while a session's tasks were
// still queued behind a running one (session_queue_test.cpp has the
// mechanism alone). Here that shape runs many times, bounded in rounds and
// in time.
#include <gtest/gtest.h>

#include <chrono>
#include <cstddef>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "service.h"
#include "sigmad/proto/dispatcher.h"

namespace sigmad::server {
namespace {

using nlohmann::json;

class DiscardingSink : public NotificationSink {
 public:
  void SendLine(std::string) override {}
};

json Request(int id, const std::string& method, json params) {
  return {{"jsonrpc", "2.0"},
          {"id", id},
          {"method", method},
          {"params", std::move(params)}};
}

// A straight run of `poses` poses with ground truth, odometry and GPS.
json UpdateParams(int poses) {
  json pose_list = json::array();
  json factors = json::array();
  factors.push_back({{"type", "prior"}, {"keys", {0}}, {"z", {0, 0, 0}}});
  for (int k = 0; k < poses; ++k) {
    pose_list.push_back({{"key", k}, {"gt", {k, 0, 0}}});
    factors.push_back(
        {{"type", "gps"}, {"keys", {k}}, {"z", {k + 0.1, -0.1, 0.01}}});
    if (k > 0) {
      factors.push_back(
          {{"type", "odom"}, {"keys", {k - 1, k}}, {"z", {1.02, 0.01, 0.0}}});
    }
  }
  return {{"session", "s-1"}, {"poses", pose_list}, {"factors", factors}};
}

// The frames of one round: the fuzz input's shape, with the session's
// queue kept busy (updates and reads queued behind each other) up to the
// end.
std::vector<std::string> RoundFrames() {
  const json model = {{"odom", {0.1, 0.1, 0.05}},
                      {"gps", {1, 1, 0.4}},
                      {"prior", {0.01, 0.01, 0.01}}};
  std::vector<std::string> frames;
  int id = 1;
  frames.push_back(
      Request(id++, "session.create",
              {{"name", "a"}, {"tags", {"train"}}, {"model", model}})
          .dump());
  frames.push_back(Request(id++, "session.update", UpdateParams(40)).dump());
  frames.push_back(
      Request(
          id++, "learn.start",
          {{"train", {{"tag", "train"}}}, {"method", "fd"}, {"iterations", 20}})
          .dump());
  frames.push_back(Request(id++, "job.subscribe", {{"job", "j-1"}}).dump());
  frames.push_back(
      Request(id++, "job.wait", {{"job", "j-1"}, {"timeout_s", 5}}).dump());
  for (int i = 0; i < 40; ++i) {
    frames.push_back(
        Request(id++, "session.info", {{"session", "s-1"}}).dump());
    frames.push_back(
        Request(id++, "session.estimate", {{"session", "s-1"}}).dump());
  }
  return frames;
}

TEST(ServiceTeardown, EveryFrameIsLetGoOfWhenTheServiceGoes) {
  constexpr int kRounds = 150;
  const auto budget = std::chrono::seconds(30);
  const auto start = std::chrono::steady_clock::now();
  const std::vector<std::string> frames = RoundFrames();
  int rounds = 0;
  for (; rounds < kRounds && std::chrono::steady_clock::now() - start < budget;
       ++rounds) {
    ServiceOptions options;
    options.compute_threads = 1;
    options.job_threads = 1;
    options.cache_idle_s = 0;
    auto dispatcher = std::make_unique<Dispatcher>();
    auto service = std::make_unique<Service>(options);
    service->Register(*dispatcher);
    auto sink = std::make_shared<DiscardingSink>();
    service->AttachConnection(1, sink);
    auto connection = std::make_shared<ConnectionState>();
    connection->id = 1;
    connection->peer = "test";
    std::vector<std::weak_ptr<int>> callbacks;
    for (const std::string& frame : frames) {
      auto held = std::make_shared<int>(0);  // lives as long as the callback
      callbacks.push_back(held);
      dispatcher->HandleFrame(frame, connection,
                              [held](const std::string&) { ++*held; });
    }
    service.reset();  // at once, with replies still owed
    std::size_t held = 0;
    for (const std::weak_ptr<int>& callback : callbacks) {
      held += callback.expired() ? 0 : 1;
    }
    ASSERT_EQ(held, 0u) << "round " << rounds << ": " << held << " of "
                        << frames.size()
                        << " frames' callbacks outlived the service";
  }
  EXPECT_GT(rounds, 0);
}

}  // namespace
}  // namespace sigmad::server
