// sigmactl against three real daemons on ephemeral loopback ports, given as
// one address list: new sessions go to the replica their first tag places
// on, --tag selections and qualified ids (ID@HOST:PORT) reach the replica
// that holds them, a learning job runs where its sessions are. Every
// command runs under `timeout`.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli/load/daemon_process.h"
#include "daemon_test_fixture.h"
#include "lib/placement.h"
#include "sigmactl_command.h"

namespace {

using nlohmann::json;
using sigmad::testing::CommandResult;

using sigmad::testing::Sigmactl;

// The command's --json output (its last line).
json JsonOf(const CommandResult& run) {
  return sigmad::testing::LastJsonLine(run.out);
}

class SigmactlReplicas : public sigmad::testing::DaemonTest {
 protected:
  SigmactlReplicas() : DaemonTest("sigmactl_replicas_") {}

  void SetUp() override {
    DaemonTest::SetUp();
    for (int i = 0; i < 3; ++i) {
      daemons_.push_back(sigmad::cli::DaemonProcess::Start(
          SIGMAD_PATH, std::chrono::seconds(20)));
      names_.push_back(daemons_.back().address());
      list_ += (i == 0 ? "" : ",") + names_.back();
    }
    const CommandResult gen =
        Sigmactl("generate --preset d1 -n 2 -t 20 --seed 3 --out " + Data());
    ASSERT_EQ(gen.status, 0) << gen.out;
  }
  void TearDown() override {
    for (auto& d : daemons_) {
      if (HasFailure()) std::cerr << "sigmad log:\n" << d.LogTail();
      EXPECT_EQ(d.Stop(std::chrono::seconds(10)), 0);
    }
    daemons_.clear();
    DaemonTest::TearDown();
  }
  std::string Data() const { return (dir_ / "d1.json").string(); }
  const std::string& PlaceOf(const std::string& tag) const {
    return names_[sigmad::client::PlaceKey(names_, tag)];
  }
  // Tags "run-0", "run-1", ... until every replica has one placed on it.
  std::vector<std::string> TagsOnEveryReplica() const {
    std::vector<std::string> tags;
    std::set<std::string> hit;
    for (int k = 0; k < 200 && hit.size() < names_.size(); ++k) {
      tags.push_back("run-" + std::to_string(k));
      hit.insert(PlaceOf(tags.back()));
    }
    EXPECT_EQ(hit.size(), names_.size());
    return tags;
  }
  // A tag placed on `replica`.
  std::string TagOn(const std::string& replica, const std::string& prefix) {
    for (int k = 0; k < 200; ++k) {
      const std::string tag = prefix + std::to_string(k);
      if (PlaceOf(tag) == replica) return tag;
    }
    ADD_FAILURE() << "no tag placed on " << replica;
    return prefix;
  }
  json Stream(const std::string& tags) {
    const CommandResult run =
        Sigmactl("stream " + Data() + tags + " --json --addr " + list_);
    EXPECT_EQ(run.status, 0) << run.out;
    return JsonOf(run);
  }

  std::vector<sigmad::cli::DaemonProcess> daemons_;
  std::vector<std::string> names_;
  std::string list_;
};

TEST_F(SigmactlReplicas, SessionsSpreadByFirstTagAndIdsReachTheirReplica) {
  const std::vector<std::string> tags = TagsOnEveryReplica();
  std::map<std::string, std::set<std::string>> placed;  // replica -> tags
  for (const std::string& tag : tags) {
    const std::string& replica = PlaceOf(tag);
    const json streamed = Stream(" --tag " + tag + " --tag all");
    EXPECT_EQ(streamed["replica"], replica);
    ASSERT_EQ(streamed["sessions"].size(), 2u);
    // Each replica numbers its own: its k-th stream makes s-(2k-1), s-2k.
    const std::size_t first = 2 * placed[replica].size() + 1;
    EXPECT_EQ(streamed["sessions"][0]["session"],
              "s-" + std::to_string(first) + "@" + replica);
    placed[replica].insert(tag);
  }
  // Each daemon on its own holds exactly the tags placed on it.
  for (const std::string& replica : names_) {
    const CommandResult run = Sigmactl("sessions --json --addr " + replica);
    ASSERT_EQ(run.status, 0) << run.out;
    std::set<std::string> held;
    const json list = JsonOf(run);
    for (const json& s : list["sessions"]) held.insert(s["tags"][0]);
    EXPECT_EQ(held, placed[replica]) << replica;
  }
  // The list sees every session, qualified; --tag asks every replica.
  const json all =
      JsonOf(Sigmactl("sessions --tag all --json --addr " + list_));
  ASSERT_EQ(all["sessions"].size(), 2 * tags.size());
  for (const json& s : all["sessions"]) {
    EXPECT_EQ(s["replica"], PlaceOf(s["tags"][0]));
    const std::string id = s["session"];
    EXPECT_EQ(id.substr(id.find('@') + 1), s["replica"]) << s;
  }

  // A qualified id reaches its replica: the same as asking it directly.
  const std::string last = names_.back();
  const CommandResult direct = Sigmactl("estimate s-2 --json --addr " + last);
  const CommandResult routed =
      Sigmactl("estimate s-2@" + last + " --json --addr " + list_);
  ASSERT_EQ(direct.status, 0) << direct.out;
  ASSERT_EQ(routed.status, 0) << routed.out;
  EXPECT_EQ(JsonOf(direct)["poses"], JsonOf(routed)["poses"]);
  EXPECT_EQ(JsonOf(routed)["poses"].size(), 20u);

  // A bare id is ambiguous over several replicas; an unknown replica too.
  CommandResult bad = Sigmactl("estimate s-1 --addr " + list_);
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.out.find("s-1@HOST:PORT"), std::string::npos) << bad.out;
  bad = Sigmactl("estimate s-1@127.0.0.1:1 --addr " + list_);
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.out.find("not one of the addresses"), std::string::npos)
      << bad.out;

  // close --tag closes on whichever replica holds them.
  const CommandResult closed =
      Sigmactl("close --tag " + tags[0] + " --json --addr " + list_);
  ASSERT_EQ(closed.status, 0) << closed.out;
  EXPECT_EQ(JsonOf(closed)["closed"],
            json({"s-1@" + PlaceOf(tags[0]), "s-2@" + PlaceOf(tags[0])}));
  const json left = JsonOf(Sigmactl("sessions --json --addr " + list_));
  EXPECT_EQ(left["sessions"].size(), 2 * tags.size() - 2);
}

TEST_F(SigmactlReplicas, ALearningJobRunsWhereItsSessionsAre) {
  // One first tag places a job's train and test sessions together.
  const std::string home = names_[1];
  const std::string run = TagOn(home, "job-");
  EXPECT_EQ(Stream(" --tag " + run + " --tag train")["replica"], home);
  EXPECT_EQ(Stream(" --tag " + run + " --tag test")["replica"], home);

  const CommandResult learn = Sigmactl(
      "learn --train-tag train --test-tag test --method fd --iterations 2 "
      "--follow --json --out " +
          (dir_ / "model.json").string() + " --addr " + list_,
      120);
  ASSERT_EQ(learn.status, 0) << learn.out;
  const json job = JsonOf(learn);
  EXPECT_EQ(job["state"], "succeeded") << learn.out;
  EXPECT_EQ(job["job"], "j-1@" + home);
  EXPECT_TRUE(job["result"].contains("test"));
  // Each iteration's line names the job the same way.
  std::istringstream lines(learn.out);
  int progress = 0;
  for (std::string line; std::getline(lines, line);) {
    const json j = json::parse(line, nullptr, false);
    if (j.is_object() && j.contains("iteration") && !j.contains("state")) {
      EXPECT_EQ(j["job"], "j-1@" + home) << line;
      ++progress;
    }
  }
  EXPECT_EQ(progress, 2) << learn.out;

  const CommandResult jobs = Sigmactl("jobs --json --addr " + list_);
  ASSERT_EQ(jobs.status, 0) << jobs.out;
  ASSERT_EQ(JsonOf(jobs)["jobs"].size(), 1u);
  EXPECT_EQ(JsonOf(jobs)["jobs"][0]["job"], "j-1@" + home);
  const CommandResult model =
      Sigmactl("model --job j-1@" + home + " --json --addr " + list_);
  ASSERT_EQ(model.status, 0) << model.out;
  EXPECT_EQ(JsonOf(model)["model"], job["result"]["model"]);
  const CommandResult wait =
      Sigmactl("jobs --wait j-1@" + home + " --json --addr " + list_);
  ASSERT_EQ(wait.status, 0) << wait.out;
  EXPECT_EQ(JsonOf(wait)["job"], "j-1@" + home);
  EXPECT_EQ(JsonOf(wait)["state"], "succeeded");
  // The learned model onto the test sessions, found by tag.
  const CommandResult set =
      Sigmactl("set-model --model " + (dir_ / "model.json").string() +
               " --tag test --json --addr " + list_);
  ASSERT_EQ(set.status, 0) << set.out;
  ASSERT_EQ(JsonOf(set)["sessions"].size(), 2u);
  EXPECT_EQ(JsonOf(set)["sessions"][0]["session"], "s-3@" + home);
  const CommandResult latest = Sigmactl("model --job latest --addr " + list_);
  EXPECT_NE(latest.status, 0);
  EXPECT_NE(latest.out.find("per daemon"), std::string::npos) << latest.out;

  // Train sessions on a second replica: the job could not see them all.
  Stream(" --tag " + TagOn(names_[2], "other-") + " --tag train");
  const CommandResult split =
      Sigmactl("gradient --tag train --json --addr " + list_);
  EXPECT_NE(split.status, 0);
  EXPECT_NE(split.out.find("on 2 daemons"), std::string::npos) << split.out;
  EXPECT_NE(split.out.find("same first tag"), std::string::npos) << split.out;
  // Named by qualified ids on one replica, they are fine.
  const CommandResult by_ids =
      Sigmactl("gradient --sessions s-1@" + home + ",s-2@" + home +
               " --json --addr " + list_);
  ASSERT_EQ(by_ids.status, 0) << by_ids.out;
  EXPECT_EQ(JsonOf(by_ids)["gradient"].size(), 6u);
}

TEST_F(SigmactlReplicas, PingAndStatsVisitEveryReplica) {
  const CommandResult ping = Sigmactl("ping --json --addr " + list_);
  ASSERT_EQ(ping.status, 0) << ping.out;
  ASSERT_EQ(JsonOf(ping)["replicas"].size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(JsonOf(ping)["replicas"][i]["address"], names_[i]);
  }
  const CommandResult stats = Sigmactl("stats --json --addr " + list_);
  ASSERT_EQ(stats.status, 0) << stats.out;
  for (const std::string& name : names_) {
    EXPECT_TRUE(JsonOf(stats)["replicas"].contains(name)) << stats.out;
  }
  // SIGMAD_ADDR takes the list too.
  const CommandResult env = sigmad::testing::RunCommand(
      "env -u SIGMAD_TOKEN SIGMAD_ADDR=" + list_ + " timeout 60 " +
      std::string(SIGMACTL_PATH) + " ping --json");
  ASSERT_EQ(env.status, 0) << env.out;
  EXPECT_EQ(JsonOf(env)["replicas"].size(), 3u);
}

TEST(SigmactlAddressList, BadListsAreClearErrors) {
  struct Case {
    std::string addr;
    std::string says;
  };
  for (const Case& c : {Case{"127.0.0.1:1,,127.0.0.1:2", "entry 2 is empty"},
                        Case{"127.0.0.1:1,", "entry 2 is empty"},
                        Case{"127.0.0.1:1,:1", "repeats 127.0.0.1:1"}}) {
    const CommandResult run = Sigmactl("ping --addr '" + c.addr + "'");
    EXPECT_NE(run.status, 0) << c.addr;
    EXPECT_NE(run.out.find(c.says), std::string::npos) << run.out;
  }
  const CommandResult load =
      Sigmactl("load --addr 127.0.0.1:1,127.0.0.1:2 --sessions 1 --steps 2");
  EXPECT_NE(load.status, 0);
  EXPECT_NE(load.out.find("one daemon"), std::string::npos) << load.out;
}

}  // namespace
