// A full disk through the service (docs/durability.md, "A failed write"):
// the data directory on a 3 MB tmpfs the test mounts (it skips where it
// may not mount), streamed into until a write fails, filled to the last
// page, freed again. Counted on the client side: every pose acknowledged
// is there after the store takes writes again and after a restart, and no
// read ever shows a pose whose update was refused.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "../../support/small_filesystem.h"
#include "fsync_policy.h"
#include "service.h"
#include "sigmad/data/nav2d.h"
#include "sigmad/proto/dispatcher.h"
#include "sigmad/proto/factor_json.h"
#include "sigmad/proto/messages.h"
#include "sigmad/proto/model_json.h"
#include "temp_dir.h"

namespace sigmad::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test_util::TempDir;

constexpr auto kDeadline = std::chrono::seconds(60);

// One request at a time to a dispatcher: the whole response.
class Client {
 public:
  explicit Client(Dispatcher& dispatcher) : dispatcher_(dispatcher) {}

  json Send(const std::string& method, const json& params) {
    const json request = {{"jsonrpc", "2.0"},
                          {"id", next_id_++},
                          {"method", method},
                          {"params", params}};
    auto box = std::make_shared<Box>();
    dispatcher_.HandleFrame(request.dump(), connection_,
                            [box](std::string line) {
                              std::lock_guard<std::mutex> lock(box->mutex);
                              box->response = json::parse(line);
                              box->cv.notify_all();
                            });
    std::unique_lock<std::mutex> lock(box->mutex);
    if (!box->cv.wait_for(lock, kDeadline,
                          [&] { return !box->response.is_null(); })) {
      ADD_FAILURE() << "no response to " << method;
    }
    return box->response;
  }
  // Sends without waiting: `done` runs with the response on the thread
  // that delivers it.
  void SendAsync(const std::string& method, const json& params,
                 std::function<void(json)> done) {
    const json request = {{"jsonrpc", "2.0"},
                          {"id", next_id_++},
                          {"method", method},
                          {"params", params}};
    dispatcher_.HandleFrame(request.dump(), connection_,
                            [done = std::move(done)](std::string line) {
                              done(json::parse(line));
                            });
  }
  json Call(const std::string& method, const json& params) {
    json response = Send(method, params);
    EXPECT_TRUE(response.contains("result")) << response.dump();
    return response.value("result", json());
  }

 private:
  struct Box {
    std::mutex mutex;
    std::condition_variable cv;
    json response;
  };
  Dispatcher& dispatcher_;
  std::shared_ptr<ConnectionState> connection_ =
      std::make_shared<ConnectionState>();
  int next_id_ = 1;
};

struct Daemon {
  explicit Daemon(const ServiceOptions& options)
      : service(std::make_unique<Service>(options)) {
    recovered = service->Recover();
    service->Register(dispatcher);
  }
  Dispatcher dispatcher;
  std::unique_ptr<Service> service;
  RecoverySummary recovered;
  Client client{dispatcher};
};

using sigmad::testing::FreeBytes;
using sigmad::testing::WriteFiller;

class DiskFullTest : public ::testing::TestWithParam<FsyncPolicy> {
 protected:
  void SetUp() override {
    mount_ = dir_.path() / "small";
    fs::create_directories(mount_);
    if (::mount("tmpfs", mount_.c_str(), "tmpfs", 0, "size=3m") != 0) {
      GTEST_SKIP() << "cannot mount a 3 MB tmpfs here (" << std::strerror(errno)
                   << "): the disk-full cycle needs root or CAP_SYS_ADMIN";
    }
    mounted_ = true;
    Nav2dOptions data = Nav2dOptions::Preset("d1");
    data.trajectories = 1;
    data.steps = 1500;
    data.seed = 5;
    dataset_ = GenerateNav2d(data);
  }
  void TearDown() override {
    if (mounted_) ::umount2(mount_.c_str(), MNT_DETACH);
  }

  ServiceOptions Options() const {
    ServiceOptions options;
    options.compute_threads = 2;
    options.job_threads = 1;
    options.store.dir = (mount_ / "data").string();
    options.store.fsync = GetParam();
    options.store.segment_bytes = 64 << 10;
    options.store.reopen_interval_ms = 50;
    return options;
  }
  // The update of pose `t` of the trajectory into `session`.
  json Update(const std::string& session, std::size_t t) const {
    const Trajectory& traj = dataset_.trajectories.front();
    json factors = json::array();
    for (const Factor& f : traj.StepFactors(t)) {
      factors.push_back(FactorToJson(f, dataset_.generating_model));
    }
    return {{"session", session},
            {"poses", {{{"key", t}, {"gt", PoseToJson(traj.ground_truth[t])}}}},
            {"factors", factors}};
  }
  // The poses every read shows of `session`: info, estimate and list.
  void ExpectPoses(Client& client, const std::string& session,
                   std::size_t poses) const {
    EXPECT_EQ(client.Call("session.info", {{"session", session}})["poses"],
              poses);
    EXPECT_EQ(
        client.Call("session.estimate", {{"session", session}})["poses"].size(),
        poses);
    const json list = client.Call("session.list", json::object());
    ASSERT_EQ(list["sessions"].size(), 1u);
    EXPECT_EQ(list["sessions"][0]["poses"], poses);
  }
  // Streams poses from *acked on until an update is refused (-32603, "not
  // acknowledged" or "refuses writes"); false if none was.
  bool StreamUntilRefused(Client& client, const std::string& session,
                          std::size_t* acked) const {
    const std::size_t total = dataset_.trajectories.front().num_steps();
    for (; *acked < total; ++*acked) {
      const json response =
          client.Send("session.update", Update(session, *acked));
      if (!response.contains("error")) continue;
      const json& error = response["error"];
      EXPECT_EQ(error["code"], -32603) << error.dump();
      const std::string message = error.value("message", "");
      EXPECT_TRUE(message.find("not acknowledged") != std::string::npos ||
                  message.find("refuses writes") != std::string::npos)
          << message;
      return true;
    }
    ADD_FAILURE() << "the disk never filled";
    return false;
  }
  json Store(Client& client) const {
    return client.Call("server.stats", json::object())["store"];
  }
  // Waits for the store's state to be `state` (the healer's period is 50 ms).
  bool WaitForState(Client& client, const std::string& state) const {
    const auto end = std::chrono::steady_clock::now() + kDeadline;
    while (std::chrono::steady_clock::now() < end) {
      if (Store(client)["state"] == state) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

  TempDir dir_;
  fs::path mount_;
  bool mounted_ = false;
  Dataset dataset_;
};

TEST_P(DiskFullTest, FullDiskRefusesThenHealsWithNothingAcknowledgedLost) {
  const std::size_t total = dataset_.trajectories.front().num_steps();
  std::size_t acked = 0;
  std::string id;
  {
    Daemon daemon(Options());
    Client& client = daemon.client;
    id = client
             .Call("session.create",
                   {{"model", ModelToJson(dataset_.generating_model)}})
             .value("session", "");
    ASSERT_FALSE(id.empty());
    // All but 128 KiB taken by a file the test frees later.
    const fs::path filler = mount_ / "filler";
    WriteFiller(filler, FreeBytes(mount_) - (128 << 10));

    // Fill: poses one at a time until a write fails.
    ASSERT_TRUE(StreamUntilRefused(client, id, &acked));
    const std::size_t at_fill = acked;
    ExpectPoses(client, id, acked);

    // Refusal: every page taken too (the segment's last page may still
    // take a few records), so no new segment can be written.
    const fs::path last = mount_ / "last-page";
    WriteFiller(last, 8 << 20);
    ASSERT_TRUE(StreamUntilRefused(client, id, &acked));
    ASSERT_TRUE(WaitForState(client, "refusing writes"));
    const std::size_t at_refusal = acked;
    const json store = Store(client);
    EXPECT_NE(store["last_error"].get<std::string>().find("No space"),
              std::string::npos)
        << store.dump();
    EXPECT_GE(store["write_failures"], 1);
    const json again = client.Send("session.update", Update(id, acked));
    ASSERT_TRUE(again.contains("error"));
    EXPECT_NE(
        again["error"]["message"].get<std::string>().find("refuses writes"),
        std::string::npos)
        << again.dump();
    EXPECT_TRUE(
        client.Send("session.create", json::object()).contains("error"));
    ExpectPoses(client, id, acked);

    // Free: the store takes writes again by itself.
    fs::remove(filler);
    fs::remove(last);
    ASSERT_TRUE(WaitForState(client, "ok"));
    EXPECT_GE(Store(client)["write_recoveries"], 1);
    ExpectPoses(client, id, acked);
    for (; acked < total; ++acked) {
      json response = client.Send("session.update", Update(id, acked));
      ASSERT_TRUE(response.contains("result"))
          << "pose " << acked << ": " << response.dump();
    }
    ExpectPoses(client, id, acked);
    std::cout << "[ disk full ] acknowledged: " << at_fill
              << " poses when a write first failed, " << at_refusal
              << " when refused, " << acked << " after the store took writes "
              << "again (" << Store(client)["write_failures"]
              << " write failures)\n";
  }
  // Restart: exactly what was acknowledged.
  Daemon daemon(Options());
  EXPECT_EQ(daemon.recovered.poses, acked);
  EXPECT_TRUE(daemon.recovered.quarantined.empty());
  ExpectPoses(daemon.client, id, acked);
  EXPECT_EQ(Store(daemon.client)["state"], "ok");
}

// Updates pipelined 16 deep (group-commit rounds hold several when the
// write fails): the acknowledged poses are a prefix of the stream, and
// exactly they are there after the refusal, after healing and after a
// restart.
TEST_P(DiskFullTest, PipelinedUpdatesAcknowledgeAPrefixAndNothingElse) {
  constexpr std::size_t kInFlight = 16;
  const std::size_t total = dataset_.trajectories.front().num_steps();
  std::size_t acked = 0;
  std::string id;
  {
    Daemon daemon(Options());
    Client& client = daemon.client;
    id = client
             .Call("session.create",
                   {{"model", ModelToJson(dataset_.generating_model)}})
             .value("session", "");
    ASSERT_FALSE(id.empty());
    const fs::path filler = mount_ / "filler";
    WriteFiller(filler, FreeBytes(mount_) - (128 << 10));
    std::mutex mutex;
    std::condition_variable cv;
    std::size_t in_flight = 0;
    bool refused = false;
    std::set<std::size_t> ok;
    for (std::size_t t = 0; t < total; ++t) {
      {
        std::unique_lock<std::mutex> lock(mutex);
        cv.wait(lock, [&] { return in_flight < kInFlight || refused; });
        if (refused) break;
        ++in_flight;
      }
      client.SendAsync("session.update", Update(id, t), [&, t](json r) {
        std::lock_guard<std::mutex> lock(mutex);
        if (r.contains("result")) ok.insert(t);
        if (r.contains("error")) refused = true;
        --in_flight;
        cv.notify_all();
      });
    }
    {
      std::unique_lock<std::mutex> lock(mutex);
      cv.wait(lock, [&] { return in_flight == 0; });
      ASSERT_TRUE(refused) << "the disk never filled";
    }
    acked = ok.size();
    // A prefix: 0 .. acked - 1.
    ASSERT_FALSE(ok.empty());
    EXPECT_EQ(*ok.rbegin(), acked - 1);
    ExpectPoses(client, id, acked);

    fs::remove(filler);
    ASSERT_TRUE(WaitForState(client, "ok"));
    ExpectPoses(client, id, acked);
    const std::size_t at_fill = acked;
    for (; acked < total; ++acked) {
      const json response = client.Send("session.update", Update(id, acked));
      ASSERT_TRUE(response.contains("result"))
          << "pose " << acked << ": " << response.dump();
    }
    std::cout << "[ disk full ] pipelined: " << at_fill
              << " poses acknowledged when a write failed, " << acked
              << " in all\n";
  }
  Daemon daemon(Options());
  EXPECT_EQ(daemon.recovered.poses, acked);
  ExpectPoses(daemon.client, id, acked);
}

INSTANTIATE_TEST_SUITE_P(Policies, DiskFullTest,
                         ::testing::Values(FsyncPolicy::kBatch,
                                           FsyncPolicy::kAlways),
                         [](const auto& info) {
                           return std::string(FsyncPolicyName(info.param));
                         });

}  // namespace
}  // namespace sigmad::server
