// The disk-full cycle from outside (docs/durability.md, "A failed write"):
// the real daemon with its data directory on a 3 MB tmpfs the test mounts
// (skipped where it may not mount). Poses acknowledged are counted on the
// client side across fill, refusal, free, writes taken again and a
// restart; `sigmactl ping`, the image's and the probes' health check,
// fails exactly while the store refuses writes.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "../support/small_filesystem.h"
#include "child_output.h"
#include "test_daemon.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using sigmad_test::Client;
using sigmad_test::Clock;
using sigmad_test::Daemon;

const json kModel = {{"odom", {0.1, 0.1, 0.05}},
                     {"gps", {1.0, 1.0, 0.1}},
                     {"prior", {0.01, 0.01, 0.01}}};

// Pose t: a prior (t = 0) or odometry from t - 1, and a gps fix.
json Update(const std::string& session, std::size_t t) {
  json factors = json::array();
  if (t == 0) {
    factors.push_back({{"type", "prior"}, {"keys", {0}}, {"z", {0, 0, 0}}});
  } else {
    factors.push_back(
        {{"type", "odom"}, {"keys", {t - 1, t}}, {"z", {1.0, 0.0, 0.01}}});
  }
  factors.push_back({{"type", "gps"},
                     {"keys", {t}},
                     {"z", {static_cast<double>(t), 0.1, 0.0}}});
  return {
      {"session", session}, {"poses", {{{"key", t}}}}, {"factors", factors}};
}

using sigmad::testing::FreeBytes;
using sigmad::testing::WriteFiller;

class SigmadDiskFull : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("sigmad_disk_full_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    if (::mount("tmpfs", dir_.c_str(), "tmpfs", 0, "size=3m") != 0) {
      GTEST_SKIP() << "cannot mount a 3 MB tmpfs here (" << std::strerror(errno)
                   << "): the disk-full cycle needs root or CAP_SYS_ADMIN";
    }
    mounted_ = true;
  }
  void TearDown() override {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  // Streams from *acked on until an update fails; false if none did.
  static bool StreamUntilRefused(Client& client, const std::string& id,
                                 std::size_t* acked, std::size_t limit) {
    for (; *acked < limit; ++*acked) {
      const json r = client.Call("session.update", Update(id, *acked));
      if (r.is_object() && r.contains("error")) {
        EXPECT_EQ(r["error"]["code"], -32603) << r.dump();
        return true;
      }
    }
    return false;
  }
  static bool WaitForState(Client& client, const std::string& state) {
    const auto end = Clock::now() + std::chrono::seconds(60);
    while (Clock::now() < end) {
      if (client.Result("server.stats")["store"]["state"] == state) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }
  static sigmad::testing::ChildOutput Ping(int port) {
    return sigmad::testing::RunSplit(
        std::string(SIGMACTL_PATH) +
        " ping --timeout 10 --addr 127.0.0.1:" + std::to_string(port));
  }

  fs::path dir_;
  bool mounted_ = false;
};

TEST_F(SigmadDiskFull, PingFailsWhileRefusingAndWritesComeBackWithNoRestart) {
  std::size_t acked = 0;
  std::string id;
  {
    Daemon daemon(dir_, {});
    ASSERT_GT(daemon.port(), 0);
    Client client(daemon.port());
    id = client.Result("session.create", {{"model", kModel}})
             .value("session", "");
    ASSERT_FALSE(id.empty());
    EXPECT_EQ(Ping(daemon.port()).status, 0);

    const fs::path filler = dir_ / "filler";
    WriteFiller(filler, FreeBytes(dir_) - (256 << 10));
    ASSERT_TRUE(StreamUntilRefused(client, id, &acked, 100000));
    WriteFiller(dir_ / "last-page", 8 << 20);
    ASSERT_TRUE(StreamUntilRefused(client, id, &acked, 100000));
    ASSERT_TRUE(WaitForState(client, "refusing writes"));
    const sigmad::testing::ChildOutput refusing = Ping(daemon.port());
    EXPECT_NE(refusing.status, 0);
    EXPECT_NE(refusing.err.find("refuses writes"), std::string::npos)
        << refusing.err;
    EXPECT_EQ(client.Result("session.info", {{"session", id}})["poses"], acked);

    fs::remove(filler);
    fs::remove(dir_ / "last-page");
    ASSERT_TRUE(WaitForState(client, "ok"));
    EXPECT_EQ(Ping(daemon.port()).status, 0);
    EXPECT_EQ(client.Result("session.info", {{"session", id}})["poses"], acked);
    const std::size_t more = acked + 500;
    EXPECT_FALSE(StreamUntilRefused(client, id, &acked, more));
    EXPECT_EQ(client.Result("session.list")["sessions"][0]["poses"], acked);
    daemon.Signal(SIGTERM);
    EXPECT_EQ(daemon.Wait(std::chrono::seconds(30)), 0);
  }
  Daemon daemon(dir_, {});
  ASSERT_GT(daemon.port(), 0);
  Client client(daemon.port());
  EXPECT_EQ(client.Result("session.info", {{"session", id}})["poses"], acked);
}

}  // namespace
