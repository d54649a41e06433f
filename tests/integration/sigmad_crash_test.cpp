// kill -9 of the real daemon while clients stream many sessions, then a
// restart on the same data directory, repeatedly: every acknowledged update
// must be there after each restart, and when the streams are complete every
// estimate must equal an uninterrupted run's, bit for bit.
//
// SIGMAD_CRASH_CYCLES (default 3) sets the number of kill/restart cycles per
// fsync policy; the acceptance run uses 20.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "sigmad/data/nav2d.h"
#include "sigmad/graph/factor_type.h"
#include "test_daemon.h"

namespace {

using nlohmann::json;
using sigmad_test::Client;
using sigmad_test::Clock;
using sigmad_test::Daemon;
using sigmad_test::PoseJson;
using sigmad_test::StepFactorsJson;
using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr std::size_t kSessions = 8;
constexpr std::size_t kSteps = 300;
constexpr std::size_t kChunk = 3;  // poses per session.update

// The session.update params for poses [begin, begin + kChunk) of `traj`.
json UpdateParams(const std::string& session, const sigmad::Trajectory& traj,
                  std::size_t begin) {
  json poses = json::array();
  json factors = json::array();
  const std::size_t end = std::min(traj.num_steps(), begin + kChunk);
  for (std::size_t t = begin; t < end; ++t) {
    json pose = {{"key", t}, {"gt", PoseJson(traj.ground_truth[t])}};
    // Every other pose comes without a guess: predicted from odometry.
    if (t % 2 == 1) pose["guess"] = PoseJson(traj.ground_truth[t]);
    poses.push_back(std::move(pose));
    for (json& f : StepFactorsJson(traj, t)) factors.push_back(std::move(f));
  }
  return {{"session", session}, {"poses", poses}, {"factors", factors}};
}

int Cycles() {
  const char* text = std::getenv("SIGMAD_CRASH_CYCLES");
  const int n = text != nullptr ? std::atoi(text) : 0;
  return n > 0 ? n : 3;
}

class SigmadCrash : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
    dir_ =
        std::filesystem::temp_directory_path() /
        ("sigmad_crash_test_" + std::to_string(::getpid()) + "_" + GetParam());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    sigmad::Nav2dOptions options = sigmad::Nav2dOptions::Preset("d1");
    options.trajectories = kSessions;
    options.steps = kSteps;
    options.seed = 11;
    data_ = sigmad::GenerateNav2d(options);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::vector<std::string> Args() const { return {"--fsync", GetParam()}; }

  std::filesystem::path dir_;
  sigmad::Dataset data_;
};

// Streams each session from `next[i]` poses on, one client per two
// sessions, until done or the daemon dies; acked[i] counts the poses of
// session i whose update was answered with a result.
void StreamUntilDeath(int port, const std::vector<std::string>& ids,
                      const sigmad::Dataset& data,
                      std::vector<std::size_t>& next,
                      std::vector<std::size_t>& acked) {
  std::vector<std::thread> clients;
  for (std::size_t c = 0; c < ids.size(); c += 2) {
    clients.emplace_back([&, c] {
      Client client(port);
      if (!client.connected()) return;
      for (;;) {
        bool progressed = false;
        for (std::size_t i = c; i < std::min(ids.size(), c + 2); ++i) {
          const sigmad::Trajectory& traj = data.trajectories[i];
          if (next[i] >= traj.num_steps()) continue;
          json response =
              client.Call("session.update", UpdateParams(ids[i], traj, next[i]),
                          seconds(20));
          if (!response.is_object() || !response.contains("result")) return;
          next[i] = std::min(traj.num_steps(), next[i] + kChunk);
          acked[i] = next[i];
          progressed = true;
        }
        if (!progressed) return;
      }
    });
  }
  for (std::thread& t : clients) t.join();
}

TEST_P(SigmadCrash, KillNineLosesNoAcknowledgedUpdate) {
  std::vector<std::string> ids;
  std::vector<std::size_t> next(kSessions, 0), acked(kSessions, 0);
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> delay_ms(10, 60);
  const int cycles = Cycles();
  std::size_t lost_unacked = 0;
  std::vector<std::size_t> killed_at;  // acknowledged poses at each kill
  for (int cycle = 0; cycle <= cycles; ++cycle) {
    Daemon daemon(dir_, Args());
    ASSERT_GT(daemon.port(), 0) << "cycle " << cycle;
    Client admin(daemon.port());
    ASSERT_TRUE(admin.connected());
    if (cycle == 0) {
      for (std::size_t i = 0; i < kSessions; ++i) {
        json created = admin.Result(
            "session.create",
            {{"name", data_.trajectories[i].name},
             {"tags", {"crash"}},
             {"model", {{"odom", {0.1, 0.1, 0.1}}, {"gps", {1.0, 1.0, 0.1}}}}});
        ids.push_back(created["session"].get<std::string>());
      }
    }
    // After a restart: every acknowledged pose is there; streaming resumes
    // where the session is (unacknowledged requests may or may not be).
    for (std::size_t i = 0; i < kSessions; ++i) {
      json info = admin.Result("session.info", {{"session", ids[i]}});
      ASSERT_TRUE(info.contains("poses")) << "cycle " << cycle << " " << ids[i];
      const std::size_t poses = info["poses"].get<std::size_t>();
      EXPECT_GE(poses, acked[i]) << "cycle " << cycle << " session " << ids[i]
                                 << ": acknowledged poses lost";
      EXPECT_LE(poses, next[i] + kChunk) << "more poses than were sent";
      if (poses < next[i]) lost_unacked += next[i] - poses;
      next[i] = poses;
      acked[i] = poses;
    }
    if (cycle == cycles) {
      StreamUntilDeath(daemon.port(), ids, data_, next, acked);
      break;
    }
    std::thread killer([&] {
      std::this_thread::sleep_for(milliseconds(delay_ms(rng)));
      daemon.Signal(SIGKILL);
    });
    StreamUntilDeath(daemon.port(), ids, data_, next, acked);
    killer.join();
    ASSERT_TRUE(daemon.Wait(seconds(10)).has_value());
    std::size_t total = 0;
    for (std::size_t a : acked) total += a;
    killed_at.push_back(total);
  }
  std::string progress;
  for (std::size_t total : killed_at) progress += " " + std::to_string(total);
  std::printf(
      "[ fsync=%s ] %d kill -9 cycles of %zu poses; acknowledged at each "
      "kill:%s; unacknowledged poses absent after restarts: %zu\n",
      GetParam(), cycles, kSessions * kSteps, progress.c_str(), lost_unacked);
  // The kills must have hit the streams in the middle.
  ASSERT_FALSE(killed_at.empty());
  EXPECT_LT(killed_at.front(), kSessions * kSteps);

  // The complete streams, restarted once more, against a daemon that never
  // crashed fed the same requests.
  std::vector<json> recovered;
  {
    Daemon daemon(dir_, Args());
    ASSERT_GT(daemon.port(), 0);
    Client client(daemon.port());
    for (std::size_t i = 0; i < kSessions; ++i) {
      ASSERT_EQ(next[i], kSteps) << ids[i] << " did not finish";
      recovered.push_back(
          client.Result("session.estimate", {{"session", ids[i]}})["poses"]);
    }
  }
  const std::filesystem::path fresh_dir = dir_ / "uninterrupted";
  std::filesystem::create_directories(fresh_dir);
  Daemon reference(fresh_dir, {"--in-memory"});
  ASSERT_GT(reference.port(), 0);
  Client client(reference.port());
  for (std::size_t i = 0; i < kSessions; ++i) {
    const std::string id =
        client
            .Result("session.create", {{"model",
                                        {{"odom", {0.1, 0.1, 0.1}},
                                         {"gps", {1.0, 1.0, 0.1}}}}})["session"]
            .get<std::string>();
    for (std::size_t begin = 0; begin < kSteps; begin += kChunk) {
      client.Result("session.update",
                    UpdateParams(id, data_.trajectories[i], begin));
    }
    const json expected =
        client.Result("session.estimate", {{"session", id}})["poses"];
    ASSERT_EQ(recovered[i].size(), expected.size());
    for (std::size_t k = 0; k < expected.size(); ++k) {
      // Bit for bit: the numbers print identically.
      EXPECT_EQ(recovered[i][k].dump(), expected[k].dump())
          << ids[i] << " pose " << k;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(FsyncPolicies, SigmadCrash,
                         ::testing::Values("always", "batch", "interval",
                                           "none"),
                         [](const auto& info) {
                           return std::string(info.param);
                         });

}  // namespace
