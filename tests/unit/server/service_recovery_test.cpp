// Recovery through the service, without a transport: requests go to a real
// Service on a Dispatcher, the service is stopped and a new one started on
// the same data directory, and what it brings back is compared with what
// the first one answered.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "../common/testing/beacon_run.h"
#include "compact_update.h"
#include "record_log.h"
#include "service.h"
#include "service_client.h"
#include "sigmad/data/nav2d.h"
#include "sigmad/proto/dispatcher.h"
#include "sigmad/proto/factor_json.h"
#include "sigmad/proto/messages.h"
#include "stored_record.h"
#include "temp_dir.h"
#include "wal.h"
#include "wal_record.h"

namespace sigmad::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test_util::Client;
using test_util::Daemon;
using test_util::kDeadline;
using test_util::TempDir;
using Clock = std::chrono::steady_clock;

Dataset Nav2d(int trajectories, int steps) {
  Nav2dOptions options = Nav2dOptions::Preset("d1");
  options.trajectories = trajectories;
  options.steps = steps;
  options.seed = 17;
  return GenerateNav2d(options);
}

// The session.update requests that stream `traj` into `session`: chunks of
// 1 to 7 poses, each pose with its ground truth, some with a guess, some
// chunks' gps factors with sigmas of their own.
std::vector<json> Updates(const std::string& session, const Trajectory& traj,
                          const ObservationModel& model, std::mt19937& rng) {
  std::uniform_int_distribution<std::size_t> chunk(1, 7);
  std::vector<json> out;
  std::size_t t = 0;
  for (int c = 0; t < traj.num_steps(); ++c) {
    const std::size_t end = std::min(traj.num_steps(), t + chunk(rng));
    json poses = json::array();
    json factors = json::array();
    for (; t < end; ++t) {
      const SE2& gt = traj.ground_truth[t];
      json pose = {{"key", t}, {"gt", PoseToJson(gt)}};
      if (c % 3 == 1) {
        pose["guess"] =
            PoseToJson(SE2(gt.x() + 0.3, gt.y() - 0.2, gt.theta() + 0.05));
      }
      poses.push_back(std::move(pose));
      for (const Factor& f : traj.StepFactors(t)) {
        json factor = FactorToJson(f, model);
        if (c % 4 == 2 && factor["type"] == "gps") {
          factor["sigmas"] = {1.5, 1.5, 0.15};
        }
        factors.push_back(std::move(factor));
      }
    }
    out.push_back(
        {{"session", session}, {"poses", poses}, {"factors", factors}});
  }
  return out;
}

// What a client can see of every session.
struct Snapshot {
  json list;
  std::map<std::string, json> info;
  std::map<std::string, json> estimate;
  std::map<std::string, json> model;
};

Snapshot Capture(Client& client) {
  Snapshot out;
  out.list = client.Call("session.list", json::object());
  for (const json& s : out.list["sessions"]) {
    const std::string id = s["session"];
    out.info[id] = client.Call("session.info", {{"session", id}});
    out.estimate[id] = client.Call("session.estimate", {{"session", id}});
    out.model[id] = client.Call("model.get", {{"session", id}});
  }
  return out;
}

void ExpectPosesNear(const json& a, const json& b, double tolerance) {
  ASSERT_EQ(a["poses"].size(), b["poses"].size());
  for (std::size_t i = 0; i < a["poses"].size(); ++i) {
    const json& p = a["poses"][i];
    const json& q = b["poses"][i];
    EXPECT_EQ(p["key"], q["key"]);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(p["pose"][k].get<double>(), q["pose"][k].get<double>(),
                  tolerance)
          << "pose " << i << " component " << k;
    }
  }
}

// The same sessions, with estimates within `tolerance` (0: bit-identical).
void ExpectSameSessions(const Snapshot& before, const Snapshot& after,
                        double tolerance) {
  EXPECT_EQ(before.list, after.list);
  for (const auto& [id, info] : before.info) {
    ASSERT_TRUE(after.info.count(id)) << id;
    const json& restored = after.info.at(id);
    if (tolerance == 0.0) {
      EXPECT_EQ(info, restored) << id;
      EXPECT_EQ(before.estimate.at(id), after.estimate.at(id)) << id;
    } else {
      for (const char* field : {"session", "name", "tags", "poses", "factors",
                                "ground_truth", "model", "updates"}) {
        EXPECT_EQ(info[field], restored[field]) << id << " " << field;
      }
      const double error = info["error"].get<double>();
      EXPECT_NEAR(restored["error"].get<double>(), error,
                  tolerance * std::max(1.0, std::abs(error)))
          << id;
      ExpectPosesNear(before.estimate.at(id), after.estimate.at(id), tolerance);
    }
    EXPECT_EQ(before.model.at(id), after.model.at(id)) << id;
  }
}

class ServiceRecoveryTest : public ::testing::Test {
 protected:
  ServiceRecoveryTest() : data_(Nav2d(3, 60)) {
    model_ = ModelToJson(data_.generating_model);
  }

  // The data directory (a crash is simulated by copying it elsewhere while
  // the service runs).
  fs::path DataDir() const { return dir_.path() / "data"; }
  ServiceOptions Options(FsyncPolicy fsync = FsyncPolicy::kBatch) const {
    return OptionsAt(DataDir(), fsync);
  }
  ServiceOptions OptionsAt(const fs::path& dir,
                           FsyncPolicy fsync = FsyncPolicy::kBatch) const {
    ServiceOptions options;
    options.compute_threads = 2;
    options.job_threads = 1;
    options.store.dir = dir.string();
    options.store.fsync = fsync;
    options.store.compact_records = compact_records_;
    options.store.segment_bytes = segment_bytes_;
    return options;
  }
  // What a crash would leave: the data directory as it is now (the records
  // of every reply sent are in it, written to the OS).
  void CrashCopy(const fs::path& to) const {
    fs::copy(DataDir(), to, fs::copy_options::recursive);
  }
  // A session's own file (its snapshot or tombstone and what was folded
  // into it), with the lsns left out.
  fs::path SessionFilePath(const std::string& id) const {
    return DataDir() / "sessions" / (id + ".snap");
  }
  std::vector<json> SessionFileRecords(const std::string& id) const {
    std::vector<json> out;
    const LogContents log =
        ReadLogFile(SessionFilePath(id), kSessionFileVersion);
    for (const std::string& payload : log.records) {
      out.push_back(DecodeStoredRecord(DecodeLsnPayload(payload)->json));
    }
    return out;
  }
  // The WAL's segments, oldest first.
  std::vector<fs::path> Segments() const {
    std::vector<fs::path> out;
    for (const auto& entry : fs::directory_iterator(DataDir() / "wal")) {
      out.push_back(entry.path());
    }
    std::sort(out.begin(), out.end());
    return out;
  }
  // The records of every session in the WAL now.
  std::vector<WalRecord> WalContents() const {
    std::vector<WalRecord> out;
    for (const fs::path& segment : Segments()) {
      for (const std::string& payload :
           ReadLogFile(segment, kWalSegmentVersion).records) {
        out.push_back(*DecodeWalPayload(payload));
      }
    }
    return out;
  }

  // Creates the three sessions and streams each trajectory into its
  // session, all requests sent at once, interleaved across the sessions.
  std::vector<std::string> CreateAndStream(Client& client) {
    const std::vector<json> creates = {
        {{"name", "run-a"}, {"tags", {"train", "a"}}, {"model", model_}},
        {{"tags", {"train"}}, {"model", model_}},
        {{"name", "run-c"},
         {"model", model_},
         {"smoother", {{"relinearize_skip", 1}}}}};
    std::vector<std::string> ids;
    std::vector<std::vector<json>> requests;
    std::mt19937 rng(5);
    for (std::size_t k = 0; k < creates.size(); ++k) {
      const json created = client.Call("session.create", creates[k]);
      ids.push_back(created["session"]);
      requests.push_back(Updates(ids.back(), data_.trajectories[k],
                                 data_.generating_model, rng));
    }
    std::vector<int> sent;
    for (std::size_t round = 0;; ++round) {
      bool any = false;
      for (const std::vector<json>& queue : requests) {
        if (round < queue.size()) {
          sent.push_back(client.Send("session.update", queue[round]));
          any = true;
        }
      }
      if (!any) break;
    }
    for (int id : sent) client.Result(id);
    return ids;
  }

  // What an in-memory daemon holds after `create` and `updates`.
  Snapshot InMemory(const json& create, const std::vector<json>& updates) {
    Daemon in_memory(OptionsAt(fs::path()));
    in_memory.client.Call("session.create", create);
    for (const json& update : updates) {
      in_memory.client.Call("session.update", update);
    }
    return Capture(in_memory.client);
  }

  // A daemon that streams the three sessions and stops; what it held.
  Snapshot StreamAndStop() {
    Daemon daemon(Options());
    CreateAndStream(daemon.client);
    return Capture(daemon.client);
  }

  TempDir dir_;
  Dataset data_;
  json model_;
  std::size_t compact_records_ = 10000;
  std::uint64_t segment_bytes_ = std::uint64_t{64} << 20;
};

// (a) Stop, start again: the same sessions, bit for bit.
TEST_F(ServiceRecoveryTest, RestartBringsBackEverySessionBitForBit) {
  Snapshot before;
  {
    Daemon daemon(Options());
    EXPECT_EQ(daemon.recovered.sessions, 0u);
    const std::vector<std::string> ids = CreateAndStream(daemon.client);
    EXPECT_EQ(ids, (std::vector<std::string>{"s-1", "s-2", "s-3"}));
    before = Capture(daemon.client);
    daemon.service->Stop();
  }
  ASSERT_EQ(before.list["sessions"].size(), 3u);
  EXPECT_EQ(before.list["sessions"][1]["name"], "s-2");  // unnamed: its id
  EXPECT_EQ(before.info["s-1"]["poses"], 60);
  EXPECT_EQ(before.info["s-1"]["ground_truth"], true);

  Daemon daemon(Options());
  EXPECT_EQ(daemon.recovered.sessions, 3u);
  EXPECT_EQ(daemon.recovered.poses, 180u);
  EXPECT_EQ(daemon.recovered.torn_tails, 0u);
  EXPECT_TRUE(daemon.recovered.quarantined.empty());
  const Snapshot after = Capture(daemon.client);
  ExpectSameSessions(before, after, 0.0);
  // Streaming goes on from where it was, and ids continue above.
  const json created =
      daemon.client.Call("session.create", {{"model", model_}});
  EXPECT_EQ(created["session"], "s-4");
  const json update = daemon.client.Call(
      "session.update",
      {{"session", "s-1"},
       {"poses", {{{"key", 60}}}},
       {"factors",
        {{{"type", "odom"}, {"keys", {59, 60}}, {"z", {1.0, 0.0, 0.0}}}}}});
  EXPECT_EQ(update["poses"], 61);
}

// Segments rolled and folded into the session files while streaming: a
// restart brings every session back bit for bit, and the old segments go.
TEST_F(ServiceRecoveryTest, RolledAndFoldedSegmentsComeBackBitForBit) {
  segment_bytes_ = 8192;
  const Snapshot before = StreamAndStop();
  Daemon daemon(Options());
  EXPECT_EQ(daemon.recovered.sessions, 3u);
  EXPECT_TRUE(daemon.recovered.quarantined.empty());
  ExpectSameSessions(before, Capture(daemon.client), 0.0);
  // After the restart every older segment is folded away.
  const auto deadline = Clock::now() + kDeadline;
  json store;
  do {
    store = daemon.client.Call("server.stats", json::object())["store"];
    if (store["wal_segments"] == 1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  } while (Clock::now() < deadline);
  EXPECT_EQ(store["wal_segments"], 1) << store.dump();
  EXPECT_GE(store["folded_segments"].get<int>(), 1) << store.dump();
  EXPECT_EQ(Segments().size(), 1u);
  daemon.service->Stop();
  Daemon again(Options());
  ExpectSameSessions(before, Capture(again.client), 0.0);
}

// A data directory of the format before the WAL (one log per session)
// loads the same sessions as a daemon that got the requests, and its logs
// become session files.
TEST_F(ServiceRecoveryTest, SessionLogsOfTheFormatBeforeTheWalAreMigrated) {
  const json create = {{"name", "old"}, {"tags", {"x"}}, {"model", model_}};
  std::mt19937 rng(4);
  const std::vector<json> updates =
      Updates("s-1", data_.trajectories[0], data_.generating_model, rng);
  Snapshot reference = InMemory(create, updates);
  fs::create_directories(DataDir() / "sessions");
  std::vector<std::string> records = {
      json{{"op", "create"}, {"id", "s-1"}, {"params", create}}.dump()};
  for (const json& update : updates) {
    records.push_back(json{{"op", "update"}, {"params", update}}.dump());
  }
  LogWriter::Create(DataDir() / "sessions" / "s-1.log", records, false);
  const std::string closed = json{{"op", "closed"}, {"id", "s-2"}}.dump();
  LogWriter::Create(DataDir() / "sessions" / "s-2.log", std::span(&closed, 1),
                    false);
  {
    Daemon daemon(Options());
    EXPECT_EQ(daemon.recovered.migrated, 2u);
    EXPECT_EQ(daemon.recovered.sessions, 1u);
    EXPECT_TRUE(daemon.recovered.quarantined.empty());
    ExpectSameSessions(reference, Capture(daemon.client), 0.0);
    EXPECT_FALSE(fs::exists(DataDir() / "sessions" / "s-1.log"));
    EXPECT_EQ(SessionFileRecords("s-1").size(), records.size());
    EXPECT_EQ(SessionFileRecords("s-2")[0]["op"], "closed");
    EXPECT_EQ(
        daemon.client.Call("session.create", {{"model", model_}})["session"],
        "s-3");
  }
  Daemon daemon(Options());
  EXPECT_EQ(daemon.recovered.migrated, 0u);
  EXPECT_EQ(daemon.recovered.sessions, 2u);
  const Snapshot after = Capture(daemon.client);
  EXPECT_EQ(reference.info["s-1"], after.info.at("s-1"));
  EXPECT_EQ(reference.estimate["s-1"], after.estimate.at("s-1"));
}

// A data directory of the daemon before the compact records (session
// files of version 2 and WAL segments of version 3, JSON records only)
// loads the same sessions as a daemon that got the requests; its records
// are folded on, and later updates are stored compact beside them.
TEST_F(ServiceRecoveryTest, AStoreOfTheJsonFormatsRecoversBitForBit) {
  const json create = {{"name", "old"}, {"model", model_}};
  std::mt19937 rng(6);
  std::vector<json> updates =
      Updates("s-1", data_.trajectories[0], data_.generating_model, rng);
  const json extra = updates.back();
  updates.pop_back();
  const Snapshot reference = InMemory(create, updates);
  std::vector<json> with_extra = updates;
  with_extra.push_back(extra);
  const Snapshot reference_extra = InMemory(create, with_extra);
  // The create and the first half in the session file, the rest in the WAL.
  std::vector<std::string> file = {EncodeLsnPayload(
      {1, json{{"op", "create"}, {"id", "s-1"}, {"params", create}}.dump()})};
  std::vector<std::string> wal;
  for (std::size_t i = 0; i < updates.size(); ++i) {
    const std::uint64_t lsn = i + 2;
    const std::string record = JsonRecord("update", updates[i]);
    if (i < updates.size() / 2) {
      file.push_back(EncodeLsnPayload({lsn, record}));
    } else {
      wal.push_back(EncodeWalPayload(lsn, 1, record));
    }
  }
  fs::create_directories(DataDir() / "sessions");
  fs::create_directories(DataDir() / "wal");
  LogWriter::Create(SessionFilePath("s-1"), file, false,
                    kJsonSessionFileVersion);
  LogWriter::Create(
      DataDir() / "wal" / Wal::SegmentName(updates.size() / 2 + 2), wal, false,
      kJsonWalSegmentVersion);
  {
    Daemon daemon(Options());
    EXPECT_EQ(daemon.recovered.sessions, 1u);
    EXPECT_TRUE(daemon.recovered.quarantined.empty());
    ExpectSameSessions(reference, Capture(daemon.client), 0.0);
    daemon.client.Call("session.update", extra);
    // The old segment is folded into the old session file, which says
    // version 4 from then on.
    const auto deadline = Clock::now() + kDeadline;
    while (daemon.client.Call("server.stats",
                              json::object())["store"]["folded_segments"] ==
               0 &&
           Clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    EXPECT_EQ(ReadLogFile(SessionFilePath("s-1"), kSessionFileVersion).version,
              kSessionFileVersion);
  }
  // The WAL now holds the extra update as a compact record.
  ASSERT_FALSE(WalContents().empty());
  EXPECT_TRUE(IsCompactUpdate(WalContents().back().json));
  Daemon daemon(Options());
  EXPECT_EQ(daemon.recovered.sessions, 1u);
  EXPECT_TRUE(daemon.recovered.quarantined.empty());
  ExpectSameSessions(reference_extra, Capture(daemon.client), 0.0);
}

// (b) With compaction, logs stay short and hold snapshots.
TEST_F(ServiceRecoveryTest, CompactedLogsComeBackWithinRounding) {
  compact_records_ = 5;
  const Snapshot before = StreamAndStop();
  for (const char* id : {"s-1", "s-2", "s-3"}) {
    const std::vector<json> file = SessionFileRecords(id);
    ASSERT_EQ(file.size(), 1u) << id;
    EXPECT_EQ(file[0]["op"], "snapshot") << id;
  }
  Daemon daemon(Options());
  EXPECT_EQ(daemon.recovered.sessions, 3u);
  EXPECT_TRUE(daemon.recovered.quarantined.empty());
  // A snapshot replays the stream as one update with every pose's guess
  // written as [x, y, θ]: the rotation rebuilt from θ (cos θ, sin θ) can
  // differ from the one the first run composed in the last bit, so the
  // linearization points, and the estimates, agree to rounding only.
  ExpectSameSessions(before, Capture(daemon.client), 1e-9);
}

// (c) A new model is stored (as a snapshot) and comes back with the
// updates after it.
// A session among declared landmarks: bearing_range to beacons (unary)
// and between poses, under a model with both bias components. The WAL's
// records replayed give the same estimate, bit for bit, as the daemon that
// received them (and one that only held them in memory); a session
// compacted to snapshots comes back within rounding.
TEST_F(ServiceRecoveryTest, BearingRangeSessionsReplayBitForBit) {
  const Trajectory run = testing::BeaconRun(7, 40);
  ObservationModel model = testing::BeaconRunTruth();
  model.SetFeatureWeight(FactorType::kBearingRange, Quantity::kBias, 0,
                         Feature::Parse("robot:0"), 0.01);
  json beacons = json::array();
  for (const auto& [id, p] : testing::BeaconRunLandmarks()) {
    beacons.push_back({{"id", id}, {"position", {p.x(), p.y()}}});
  }
  const json create = {{"name", "landmarks"},
                       {"model", ModelToJson(model)},
                       {"beacons", beacons}};
  // The factors as a file holds them: the model gives their sigmas.
  Trajectory applied;
  for (std::size_t t = 0; t < run.num_steps(); ++t) {
    std::vector<Factor> step(run.StepFactors(t).begin(),
                             run.StepFactors(t).end());
    for (Factor& f : step) model.Apply(f);
    applied.AddStep(step);
  }
  applied.ground_truth = run.ground_truth;
  std::mt19937 rng(3);
  std::vector<json> updates = Updates("s-1", applied, model, rng);
  // Robot-to-robot sightings, pose to pose, in the last update.
  json& last = updates.back();
  const Key newest = last["poses"].back()["key"];
  last["factors"].push_back({{"type", "bearing_range"},
                             {"keys", {newest, newest - 10}},
                             {"z", {0.3, 4.0}},
                             {"sigmas", {0.1, 0.5}}});
  std::size_t seen = 0;
  for (const json& u : updates) {
    for (const json& f : u["factors"]) {
      if (f["type"] != "bearing_range" || !f.contains("beacon")) continue;
      ++seen;
      EXPECT_FALSE(f.contains("sigmas")) << f.dump();
    }
  }
  ASSERT_GT(seen, 50u);
  for (bool snapshots : {false, true}) {
    // The WAL's update records alone, or snapshots every 4 records.
    SCOPED_TRACE(snapshots ? "snapshots" : "update records");
    compact_records_ = snapshots ? 4 : 10000;
    const fs::path dir = dir_.path() / (snapshots ? "snapshots" : "records");
    Snapshot before;
    {
      Daemon daemon(OptionsAt(dir));
      daemon.client.Call("session.create", create);
      for (const json& u : updates) daemon.client.Call("session.update", u);
      before = Capture(daemon.client);
      daemon.service->Stop();
    }
    EXPECT_EQ(before.info["s-1"]["poses"], 40);
    Daemon daemon(OptionsAt(dir));
    EXPECT_EQ(daemon.recovered.sessions, 1u);
    EXPECT_TRUE(daemon.recovered.quarantined.empty());
    // A snapshot's guesses are written as [x, y, θ]: rounding only
    // (CompactedLogsComeBackWithinRounding).
    ExpectSameSessions(before, Capture(daemon.client), snapshots ? 1e-9 : 0.0);
    const Snapshot memory = InMemory(create, updates);
    EXPECT_EQ(before.estimate.at("s-1"), memory.estimate.at("s-1"));
  }
}

TEST_F(ServiceRecoveryTest, SetModelSurvivesARestart) {
  const json new_model = {{"odom", {0.2, 0.2, 0.05}}, {"gps", {1.5, 1.5, 0.2}}};
  Snapshot before;
  {
    Daemon daemon(Options());
    std::mt19937 rng(9);
    const std::vector<json> first =
        Updates("s-1", data_.trajectories[0], data_.generating_model, rng);
    daemon.client.Call("session.create",
                       {{"name", "m"}, {"tags", {"x"}}, {"model", model_}});
    for (std::size_t i = 0; i < first.size(); ++i) {
      if (i == first.size() / 2) {
        const json set = daemon.client.Call(
            "session.set_model", {{"session", "s-1"}, {"model", new_model}});
        EXPECT_EQ(set["session"], "s-1");
        // The history before it is one snapshot now.
        const std::vector<json> file = SessionFileRecords("s-1");
        ASSERT_EQ(file.size(), 1u);
        EXPECT_EQ(file[0]["op"], "snapshot");
      }
      daemon.client.Call("session.update", first[i]);
    }
    before = Capture(daemon.client);
  }
  EXPECT_EQ(before.model["s-1"]["model"], new_model);
  Daemon daemon(Options());
  EXPECT_EQ(daemon.recovered.sessions, 1u);
  const Snapshot after = Capture(daemon.client);
  EXPECT_EQ(after.model.at("s-1")["model"], new_model);
  EXPECT_EQ(after.info.at("s-1")["model"], new_model);
  ExpectSameSessions(before, after, 1e-9);
}

// (d) A closed session stays closed and its id is not handed out again.
TEST_F(ServiceRecoveryTest, ClosedSessionsStayClosedAndIdsAreNotReused) {
  {
    Daemon daemon(Options());
    CreateAndStream(daemon.client);
    EXPECT_EQ(daemon.client.Call("session.close", {{"session", "s-3"}}),
              json({{"closed", true}}));
    EXPECT_EQ(daemon.client.Call("session.close", {{"session", "s-1"}}),
              json({{"closed", true}}));
    const std::vector<json> tombstone = SessionFileRecords("s-3");
    ASSERT_EQ(tombstone.size(), 1u);
    EXPECT_EQ(tombstone[0]["op"], "closed");
  }
  {
    Daemon daemon(Options());
    EXPECT_EQ(daemon.recovered.sessions, 1u);
    const json list = daemon.client.Call("session.list", json::object());
    ASSERT_EQ(list["sessions"].size(), 1u);
    EXPECT_EQ(list["sessions"][0]["session"], "s-2");
    EXPECT_EQ(list["sessions"][0]["poses"], 60);
    for (const char* id : {"s-1", "s-3"}) {
      EXPECT_EQ(
          daemon.client.CallError("session.info", {{"session", id}})["code"],
          static_cast<int>(RpcErrorCode::kUnknownSession))
          << id;
    }
    EXPECT_EQ(
        daemon.client.Call("session.create", {{"model", model_}})["session"],
        "s-4");
  }
  Daemon daemon(Options());
  EXPECT_EQ(daemon.recovered.sessions, 2u);  // s-2 and the empty s-4
  EXPECT_EQ(
      daemon.client.Call("session.create", {{"model", model_}})["session"],
      "s-5");
}

// (e) The WAL damaged in the middle: the segment is moved aside, the
// sessions that need a record of it are quarantined, the others (whose
// snapshots cover it) load, and the ids stay taken.
TEST_F(ServiceRecoveryTest, DamagedWalQuarantinesTheSessionsThatNeedIt) {
  Snapshot before;
  {
    Daemon daemon(Options());
    CreateAndStream(daemon.client);
    for (const char* id : {"s-1", "s-2"}) {
      daemon.client.Call("session.set_model",
                         {{"session", id}, {"model", model_}});
    }
    before = Capture(daemon.client);
  }
  const std::vector<fs::path> segments = Segments();
  ASSERT_EQ(segments.size(), 1u);
  {
    std::string bytes;
    {
      std::ifstream in(segments[0], std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    bytes[bytes.size() / 2] ^= 0x01;
    std::ofstream(segments[0], std::ios::binary | std::ios::trunc) << bytes;
    ASSERT_TRUE(
        ParseLog(bytes, segments[0].string(), kWalSegmentVersion).corruption);
  }
  Daemon daemon(Options());
  EXPECT_EQ(daemon.recovered.sessions, 2u);
  ASSERT_EQ(daemon.recovered.quarantined.size(), 2u);
  EXPECT_EQ(daemon.recovered.quarantined[0].rfind("wal/", 0), 0u)
      << daemon.recovered.quarantined[0];
  EXPECT_EQ(daemon.recovered.quarantined[1].rfind("s-3: ", 0), 0u)
      << daemon.recovered.quarantined[1];
  EXPECT_FALSE(fs::exists(segments[0]));
  EXPECT_TRUE(fs::exists(DataDir() / "quarantine" /
                         ("wal-" + segments[0].filename().string())));
  EXPECT_EQ(SessionFileRecords("s-3")[0]["op"], "quarantined");

  const json stats = daemon.client.Call("server.stats", json::object());
  EXPECT_EQ(stats["sessions"], 2);
  EXPECT_EQ(stats["store"]["enabled"], true);
  EXPECT_EQ(stats["store"]["quarantined"].size(), 2u);
  EXPECT_EQ(
      daemon.client.CallError("session.info", {{"session", "s-3"}})["code"],
      static_cast<int>(RpcErrorCode::kUnknownSession));
  const Snapshot after = Capture(daemon.client);
  for (const char* id : {"s-1", "s-2"}) {
    EXPECT_EQ(before.info[id]["poses"], after.info.at(id)["poses"]) << id;
    ExpectPosesNear(before.estimate[id], after.estimate.at(id), 1e-9);
  }
  EXPECT_EQ(
      daemon.client.Call("session.create", {{"model", model_}})["session"],
      "s-4");
}

// A crash (no Stop): the directory holds every acknowledged update, also
// with fsync "none" and with logs being compacted.
TEST_F(ServiceRecoveryTest, CrashLeavesEveryAcknowledgedUpdate) {
  compact_records_ = 7;
  const fs::path crashed = dir_.path() / "crashed";
  Snapshot before;
  Daemon daemon(Options(FsyncPolicy::kNone));
  CreateAndStream(daemon.client);
  before = Capture(daemon.client);
  CrashCopy(crashed);
  Daemon restarted(OptionsAt(crashed, FsyncPolicy::kNone));
  EXPECT_EQ(restarted.recovered.sessions, 3u);
  EXPECT_EQ(restarted.recovered.torn_tails, 0u);
  EXPECT_TRUE(restarted.recovered.quarantined.empty());
  ExpectSameSessions(before, Capture(restarted.client), 1e-9);
}

// A record cut short at the end of a log is dropped with a warning; the
// session loads and streaming goes on after it.
TEST_F(ServiceRecoveryTest, TornTailIsDroppedAndStreamingGoesOn) {
  Snapshot before;
  {
    Daemon daemon(Options());
    CreateAndStream(daemon.client);
    before = Capture(daemon.client);
  }
  const std::string frame = FrameRecord(EncodeWalPayload(
      WalContents().back().lsn + 1, 2,
      json{{"op", "update"}, {"params", {{"session", "s-2"}}}}.dump()));
  std::ofstream(Segments().back(), std::ios::binary | std::ios::app)
      << frame.substr(0, frame.size() / 2);
  {
    Daemon daemon(Options());
    EXPECT_EQ(daemon.recovered.sessions, 3u);
    EXPECT_EQ(daemon.recovered.torn_tails, 1u);
    EXPECT_TRUE(daemon.recovered.quarantined.empty());
    ExpectSameSessions(before, Capture(daemon.client), 0.0);
    const json update = daemon.client.Call(
        "session.update",
        {{"session", "s-2"},
         {"poses", {{{"key", 60}}}},
         {"factors",
          {{{"type", "odom"}, {"keys", {59, 60}}, {"z", {1.0, 0.0, 0.0}}}}}});
    EXPECT_EQ(update["poses"], 61);
  }
  Daemon daemon(Options());
  EXPECT_EQ(daemon.recovered.torn_tails, 0u);
  EXPECT_EQ(daemon.recovered.poses, 181u);
  EXPECT_EQ(daemon.client.Call("session.info", {{"session", "s-2"}})["poses"],
            61);
}

// Whole records that the update path rejects: that session is quarantined,
// the others load.
TEST_F(ServiceRecoveryTest, LogThatFailsToReplayIsQuarantined) {
  Snapshot before;
  {
    Daemon daemon(Options());
    CreateAndStream(daemon.client);
    before = Capture(daemon.client);
  }
  const auto append = [&](std::uint64_t session, const json& record) {
    const fs::path segment = Segments().back();
    const LogContents log = ReadLogFile(segment, kWalSegmentVersion);
    LogWriter::Open(segment, log.valid_bytes)
        ->Append(EncodeWalPayload(WalContents().back().lsn + 1, session,
                                  record.dump()));
  };
  // A pose out of order, and an operation this version does not know.
  append(2, {{"op", "update"},
             {"params", {{"session", "s-2"}, {"poses", {{{"key", 0}}}}}}});
  append(3, {{"op", "rename"}, {"params", {{"session", "s-3"}}}});
  Daemon daemon(Options());
  EXPECT_EQ(daemon.recovered.sessions, 1u);
  ASSERT_EQ(daemon.recovered.quarantined.size(), 2u);
  for (const std::string& q : daemon.recovered.quarantined) {
    EXPECT_NE(q.find("replay failed"), std::string::npos) << q;
  }
  // Their records are set aside (as WAL records, or in their session files
  // if the segment was folded already), tombstones keep the ids.
  std::set<std::string> aside;
  for (const auto& entry : fs::directory_iterator(DataDir() / "quarantine")) {
    const std::string file = entry.path().filename().string();
    aside.insert(file.substr(0, file.find('.')));
  }
  EXPECT_EQ(aside, (std::set<std::string>{"s-2", "s-3"}));
  EXPECT_EQ(SessionFileRecords("s-2")[0]["op"], "quarantined");
  const json stats = daemon.client.Call("server.stats", json::object());
  EXPECT_EQ(stats["store"]["quarantined"].size(), 2u);
  const json list = daemon.client.Call("session.list", json::object());
  ASSERT_EQ(list["sessions"].size(), 1u);
  EXPECT_EQ(list["sessions"][0]["session"], "s-1");
  EXPECT_EQ(daemon.client.Call("session.estimate", {{"session", "s-1"}}),
            before.estimate["s-1"]);
  EXPECT_EQ(
      daemon.client.Call("session.create", {{"model", model_}})["session"],
      "s-4");
}

// (f) Jobs: a finished one comes back with its result; one stopped by a
// shutdown comes back interrupted and job.resume finishes it.
class ServiceJobRecoveryTest : public ServiceRecoveryTest {
 protected:
  // Two small sessions with ground truth, tagged "train".
  void CreateTrainingSessions(Client& client) {
    const Dataset small = Nav2d(2, 25);
    std::mt19937 rng(3);
    for (const Trajectory& traj : small.trajectories) {
      const std::string id =
          client.Call("session.create",
                      {{"tags", {"train"}}, {"model", model_}})["session"];
      for (const json& update :
           Updates(id, traj, small.generating_model, rng)) {
        client.Call("session.update", update);
      }
    }
  }
  static json WaitJob(Client& client, const std::string& job) {
    return client.Call("job.wait", {{"job", job}, {"timeout_s", 60}});
  }
  // A job that runs every one of its iterations: gradient descent has no
  // convergence test to stop it early.
  static std::string StartLongJob(Client& client, int iterations) {
    return client.Call("learn.start", {{"train", {{"tag", "train"}}},
                                       {"method", "fd"},
                                       {"optimizer", "gd"},
                                       {"lr", 0.01},
                                       {"iterations", iterations}})["job"];
  }
  // Polls job.get until the job's iteration is at least `iteration`; the
  // last job.get.
  static json AwaitIteration(Client& client, const std::string& job,
                             int iteration) {
    const auto deadline = Clock::now() + kDeadline;
    for (;;) {
      json got = client.Call("job.get", {{"job", job}});
      const bool going = got["state"] == "queued" || got["state"] == "running";
      if (!going || got["iteration"].get<int>() >= iteration ||
          Clock::now() > deadline) {
        return got;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  // Starts a long job, stops the service once it recorded 3 iterations
  // (the stop may or may not let a 4th finish); the job (with its history)
  // after the stop.
  json StartAndInterrupt(int iterations) {
    Daemon daemon(Options());
    CreateTrainingSessions(daemon.client);
    const std::string id = StartLongJob(daemon.client, iterations);
    const json job = AwaitIteration(daemon.client, id, 3);
    EXPECT_GE(job["iteration"].get<int>(), 3) << job.dump();
    EXPECT_EQ(job["state"], "running") << job.dump();
    daemon.service->Stop();
    return daemon.client.Call("job.get", {{"job", id}});
  }
};

TEST_F(ServiceJobRecoveryTest, FinishedJobComesBackWithItsResult) {
  json job;
  json model;
  {
    Daemon daemon(Options());
    CreateTrainingSessions(daemon.client);
    const std::string id =
        daemon.client.Call("learn.start", {{"train", {{"tag", "train"}}},
                                           {"test", {{"sessions", {"s-2"}}}},
                                           {"method", "fd"},
                                           {"iterations", 3}})["job"];
    EXPECT_EQ(id, "j-1");
    EXPECT_EQ(WaitJob(daemon.client, id)["state"], "succeeded");
    job = daemon.client.Call("job.get", {{"job", id}});
    model = daemon.client.Call("model.get", {{"job", id}});
  }
  EXPECT_EQ(job["state"], "succeeded");
  EXPECT_EQ(job["history"].size(), 3u);
  EXPECT_TRUE(job["result"].contains("test"));
  Daemon daemon(Options());
  EXPECT_EQ(daemon.recovered.jobs, 1u);
  EXPECT_EQ(daemon.recovered.interrupted_jobs, 0u);
  EXPECT_EQ(daemon.client.Call("job.get", {{"job", "j-1"}}), job);
  EXPECT_EQ(daemon.client.Call("model.get", {{"job", "j-1"}}), model);
  const json list = daemon.client.Call("job.list", json::object());
  ASSERT_EQ(list["jobs"].size(), 1u);
  EXPECT_EQ(list["jobs"][0]["state"], "succeeded");
  // A finished job cannot be resumed.
  EXPECT_EQ(daemon.client.CallError("job.resume", {{"job", "j-1"}})["code"],
            static_cast<int>(RpcErrorCode::kInvalidParams));
}

// The iterations of a job's history, in order.
std::vector<int> Iterations(const json& job) {
  std::vector<int> out;
  for (const json& entry : job["history"]) out.push_back(entry["iteration"]);
  return out;
}

// The history holds iterations 1, 2, 3, ... once each; a job that
// succeeded ran all it was asked for, or stopped early by converging.
void ExpectWholeHistory(const json& job) {
  const std::vector<int> done = Iterations(job);
  for (std::size_t i = 0; i < done.size(); ++i) {
    ASSERT_EQ(done[i], static_cast<int>(i) + 1) << json(done).dump();
  }
  if (job["state"] != "succeeded") return;
  EXPECT_EQ(static_cast<int>(done.size()), job["iteration"].get<int>());
  if (job["result"]["termination"] == "iterations") {
    EXPECT_EQ(static_cast<int>(done.size()), job["iterations"].get<int>());
  } else {
    EXPECT_EQ(job["result"]["termination"], "converged");
    EXPECT_LE(static_cast<int>(done.size()), job["iterations"].get<int>());
  }
}

TEST_F(ServiceJobRecoveryTest, InterruptedJobResumesAfterARestart) {
  constexpr int kIterations = 100;
  const json interrupted = StartAndInterrupt(kIterations);
  // A shutdown interrupts; it does not cancel.
  EXPECT_EQ(interrupted["state"], "interrupted") << interrupted.dump();
  const std::vector<int> done_before = Iterations(interrupted);
  ASSERT_GE(done_before.size(), 3u);
  ASSERT_LT(done_before.size(), static_cast<std::size_t>(kIterations));

  json finished;
  {
    Daemon daemon(Options());
    EXPECT_EQ(daemon.recovered.jobs, 1u);
    EXPECT_EQ(daemon.recovered.interrupted_jobs, 1u);
    const json restored = daemon.client.Call("job.get", {{"job", "j-1"}});
    EXPECT_EQ(restored["state"], "interrupted");
    EXPECT_EQ(restored["history"], interrupted["history"]);
    const json stats = daemon.client.Call("server.stats", json::object());
    EXPECT_EQ(stats["jobs"]["interrupted"], 1);

    const json resumed = daemon.client.Call("job.resume", {{"job", "j-1"}});
    EXPECT_EQ(resumed["state"], "queued");
    EXPECT_EQ(WaitJob(daemon.client, "j-1")["state"], "succeeded");
    finished = daemon.client.Call("job.get", {{"job", "j-1"}});
    EXPECT_EQ(finished["state"], "succeeded");
    EXPECT_TRUE(finished["result"].is_object());
    ExpectWholeHistory(finished);
    EXPECT_GT(finished["history"].size(), done_before.size());
    // The iterations before the last checkpoint are those of the first run.
    for (std::size_t i = 0; i + 1 < done_before.size(); ++i) {
      EXPECT_EQ(finished["history"][i], interrupted["history"][i]) << i;
    }
    EXPECT_EQ(daemon.client.CallError("job.resume", {{"job", "j-1"}})["code"],
              static_cast<int>(RpcErrorCode::kInvalidParams));
    // A new job gets a new id.
    const std::string next = daemon.client.Call(
        "learn.start",
        {{"train", {{"tag", "train"}}}, {"method", "mle"}})["job"];
    EXPECT_EQ(next, "j-2");
    WaitJob(daemon.client, next);
  }
  // The resumed run is stored too.
  Daemon daemon(Options());
  EXPECT_EQ(daemon.recovered.jobs, 2u);
  EXPECT_EQ(daemon.recovered.interrupted_jobs, 0u);
  EXPECT_EQ(daemon.client.Call("job.get", {{"job", "j-1"}}), finished);
}

// Once a bug, kept as a regression test: a job stopped by a shutdown reports
// "iteration" = the number of iterations run (JobRunner::Run sets offset +
// summary.iterations), while the same job restored from its log reports the
// 0-based iteration of its last checkpoint (JobRunner::Restore), one less: the
// job looks different before and after the restart.
TEST_F(ServiceJobRecoveryTest,
       InterruptedJobShowsTheSameIterationAfterARestart) {
  const json interrupted = StartAndInterrupt(1000);
  ASSERT_EQ(interrupted["state"], "interrupted");
  Daemon daemon(Options());
  const json restored = daemon.client.Call("job.get", {{"job", "j-1"}});
  EXPECT_EQ(restored["history"], interrupted["history"]);
  EXPECT_EQ(restored["iteration"], interrupted["iteration"]);
}

// Once a bug, kept as a regression test: after job.resume, the result's
// "iterations" (and "total_s", "time_per_iteration_s") describe only the run
// since the resume (JobRunner::Run copies TrainerSummary::iterations of the
// resumed Trainer), not the job: a job that ran 0..k-1, was resumed at k and
// converged after m more reports "iterations": m, while its history and its
// "iteration" count k + m.
TEST_F(ServiceJobRecoveryTest, ResumedJobResultCountsAllItsIterations) {
  const json interrupted = StartAndInterrupt(100);
  ASSERT_EQ(interrupted["state"], "interrupted");
  Daemon daemon(Options());
  daemon.client.Call("job.resume", {{"job", "j-1"}});
  const json finished = WaitJob(daemon.client, "j-1");
  ASSERT_EQ(finished["state"], "succeeded");
  const json job = daemon.client.Call("job.get", {{"job", "j-1"}});
  EXPECT_EQ(job["result"]["iterations"], job["history"].size());
  EXPECT_EQ(job["result"]["iterations"], job["iteration"]);
}

// A crash (no Stop) while the job runs, twice: once in the first run and
// once after job.resume; each time it comes back interrupted with the
// checkpoints that were written, and finally runs to the end.
TEST_F(ServiceJobRecoveryTest, JobRunningAtACrashComesBackInterrupted) {
  constexpr int kIterations = 100;
  const fs::path first_crash = dir_.path() / "crash-1";
  const fs::path second_crash = dir_.path() / "crash-2";
  {
    Daemon daemon(Options());
    CreateTrainingSessions(daemon.client);
    const std::string id = StartLongJob(daemon.client, kIterations);
    ASSERT_EQ(id, "j-1");
    ASSERT_EQ(AwaitIteration(daemon.client, id, 2)["state"], "running");
    CrashCopy(first_crash);
  }
  int resumed_from = 0;
  {
    Daemon daemon(OptionsAt(first_crash));
    EXPECT_EQ(daemon.recovered.interrupted_jobs, 1u);
    const json restored = daemon.client.Call("job.get", {{"job", "j-1"}});
    ASSERT_EQ(restored["state"], "interrupted");
    const std::vector<int> done = Iterations(restored);
    ASSERT_GE(done.size(), 2u);
    for (std::size_t i = 0; i < done.size(); ++i) {
      EXPECT_EQ(done[i], static_cast<int>(i) + 1);
    }
    const json resumed = daemon.client.Call("job.resume", {{"job", "j-1"}});
    EXPECT_EQ(resumed["state"], "queued");
    // The last recorded iteration runs again.
    resumed_from = resumed["iteration"];
    EXPECT_EQ(resumed_from, done.back() - 1);
    const json job = AwaitIteration(daemon.client, "j-1", resumed_from + 3);
    ASSERT_EQ(job["state"], "running") << job.dump();
    // A crash of the data directory copy and the directory it was
    // restarted from.
    fs::copy(first_crash, second_crash, fs::copy_options::recursive);
  }
  Daemon daemon(OptionsAt(second_crash));
  EXPECT_EQ(daemon.recovered.interrupted_jobs, 1u);
  const json restored = daemon.client.Call("job.get", {{"job", "j-1"}});
  ASSERT_EQ(restored["state"], "interrupted");
  const std::vector<int> done = Iterations(restored);
  ASSERT_GE(done.size(), static_cast<std::size_t>(resumed_from + 2));
  for (std::size_t i = 0; i < done.size(); ++i) {
    EXPECT_EQ(done[i], static_cast<int>(i) + 1);
  }
  daemon.client.Call("job.resume", {{"job", "j-1"}});
  EXPECT_EQ(WaitJob(daemon.client, "j-1")["state"], "succeeded");
  ExpectWholeHistory(daemon.client.Call("job.get", {{"job", "j-1"}}));
}

// A cancelled job stays cancelled; a job still queued at the shutdown
// comes back interrupted, without history, and resumes from the start.
TEST_F(ServiceJobRecoveryTest, CancelledAndQueuedJobsAfterARestart) {
  {
    Daemon daemon(Options());  // one job thread: the second job waits
    CreateTrainingSessions(daemon.client);
    const std::string cancelled = StartLongJob(daemon.client, 1000);
    const std::string queued = StartLongJob(daemon.client, 1000);
    ASSERT_EQ(AwaitIteration(daemon.client, cancelled, 1)["state"], "running");
    EXPECT_EQ(daemon.client.Call("job.get", {{"job", queued}})["state"],
              "queued");
    // The reply is the job as the cancel finds it (PROTOCOL.md, job.cancel):
    // running; it stops after its current iteration.
    EXPECT_EQ(daemon.client.Call("job.cancel", {{"job", cancelled}})["state"],
              "running");
    EXPECT_EQ(WaitJob(daemon.client, cancelled)["state"], "cancelled");
    daemon.service->Stop();
    EXPECT_EQ(daemon.client.Call("job.get", {{"job", queued}})["state"],
              "interrupted");
  }
  Daemon daemon(Options());
  EXPECT_EQ(daemon.recovered.jobs, 2u);
  EXPECT_EQ(daemon.recovered.interrupted_jobs, 1u);
  const json cancelled = daemon.client.Call("job.get", {{"job", "j-1"}});
  EXPECT_EQ(cancelled["state"], "cancelled");
  EXPECT_TRUE(cancelled["result"].is_object());
  EXPECT_EQ(daemon.client.CallError("job.resume", {{"job", "j-1"}})["code"],
            static_cast<int>(RpcErrorCode::kInvalidParams));
  const json queued = daemon.client.Call("job.get", {{"job", "j-2"}});
  EXPECT_EQ(queued["state"], "interrupted");
  ExpectWholeHistory(queued);
  const std::size_t done_before = queued["history"].size();
  daemon.client.Call("job.resume", {{"job", "j-2"}});
  const json running =
      AwaitIteration(daemon.client, "j-2", static_cast<int>(done_before) + 3);
  ASSERT_EQ(running["state"], "running") << running.dump();
  const json progressed = daemon.client.Call("job.get", {{"job", "j-2"}});
  ExpectWholeHistory(progressed);
  EXPECT_GE(progressed["history"].size(), done_before + 3);
  daemon.client.Call("job.cancel", {{"job", "j-2"}});
  EXPECT_EQ(WaitJob(daemon.client, "j-2")["state"], "cancelled");
}

// (g) A stored request is answered only once its record is in the WAL.
class AcknowledgementTest : public ServiceRecoveryTest,
                            public ::testing::WithParamInterface<FsyncPolicy> {
};

TEST_P(AcknowledgementTest, EveryReplyFollowsItsRecord) {
  Daemon daemon(Options(GetParam()));
  Client& client = daemon.client;
  EXPECT_EQ(client.Call("session.create", {{"model", model_}})["session"],
            "s-1");
  const auto stored = [&] { return WalContents().size(); };
  EXPECT_EQ(stored(), 1u);
  std::mt19937 rng(1);
  const std::vector<json> updates =
      Updates("s-1", data_.trajectories[0], data_.generating_model, rng);
  ASSERT_GE(updates.size(), 10u);
  // One at a time: after each reply, the file holds exactly that many.
  const std::size_t one_by_one = updates.size() / 2;
  for (std::size_t i = 0; i < one_by_one; ++i) {
    client.Call("session.update", updates[i]);
    EXPECT_EQ(stored(), 2 + i) << i;
  }
  // All at once: when a reply is delivered, its record is in the file
  // (with perhaps some of the later ones).
  std::mutex mutex;
  std::vector<std::size_t> seen(updates.size(), 0);
  std::vector<int> ids;
  for (std::size_t i = one_by_one; i < updates.size(); ++i) {
    ids.push_back(
        client.Send("session.update", updates[i], [&, i](const json&) {
          const std::size_t n = stored();
          std::lock_guard<std::mutex> lock(mutex);
          seen[i] = n;
        }));
  }
  for (int id : ids) client.Result(id);
  std::lock_guard<std::mutex> lock(mutex);
  for (std::size_t i = one_by_one; i < updates.size(); ++i) {
    EXPECT_GE(seen[i], 2 + i) << i;
  }
  EXPECT_EQ(stored(), 1 + updates.size());
  // A rejected update is not stored.
  EXPECT_EQ(
      client.CallError("session.update",
                       {{"session", "s-1"}, {"poses", {{{"key", 0}}}}})["code"],
      static_cast<int>(RpcErrorCode::kInvalidParams));
  EXPECT_EQ(stored(), 1 + updates.size());
}

INSTANTIATE_TEST_SUITE_P(
    Policies, AcknowledgementTest,
    ::testing::Values(FsyncPolicy::kAlways, FsyncPolicy::kBatch,
                      FsyncPolicy::kInterval, FsyncPolicy::kNone),
    [](const auto& info) { return std::string(FsyncPolicyName(info.param)); });

}  // namespace
}  // namespace sigmad::server
