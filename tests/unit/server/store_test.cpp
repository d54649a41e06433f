// The durable store: the WAL of session records and the session files,
// acknowledgement under each fsync policy, segment folding, recovery (torn
// tails, damage and quarantine, tombstones, ids), the migration of session
// logs from before the WAL, and job logs.
#include "store.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "record_log.h"
#include "sigmad/error.h"
#include "stored_record.h"
#include "temp_dir.h"
#include "wal_record.h"

namespace sigmad::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test_util::TempDir;
using Clock = std::chrono::steady_clock;

constexpr auto kDeadline = std::chrono::seconds(20);

std::string Rec(const std::string& op, int i) {
  return json{{"op", op}, {"i", i}}.dump();
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

void AppendBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::app);
  out << bytes;
}

// Counts the calls of each acknowledgement and what they carried.
class Acks {
 public:
  AckCallback Make(int i) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (static_cast<int>(calls_.size()) <= i) calls_.resize(i + 1);
    }
    return [this, i](std::exception_ptr e) {
      std::lock_guard<std::mutex> lock(mutex_);
      Call& call = calls_[i];
      ++call.count;
      call.failed = call.failed || e != nullptr;
      call.thread = std::this_thread::get_id();
      order_.push_back(i);
      cv_.notify_all();
    };
  }
  // Waits until `n` acknowledgements ran in all (false after the deadline).
  bool AwaitTotal(std::size_t n) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, kDeadline, [&] { return order_.size() >= n; });
  }
  int count(int i) {
    std::lock_guard<std::mutex> lock(mutex_);
    return calls_[i].count;
  }
  bool failed(int i) {
    std::lock_guard<std::mutex> lock(mutex_);
    return calls_[i].failed;
  }
  std::thread::id thread(int i) {
    std::lock_guard<std::mutex> lock(mutex_);
    return calls_[i].thread;
  }
  std::vector<int> order() {
    std::lock_guard<std::mutex> lock(mutex_);
    return order_;
  }

 private:
  struct Call {
    int count = 0;
    bool failed = false;
    std::thread::id thread;
  };
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<Call> calls_;
  std::vector<int> order_;
};

// Polls `done` until it holds or the deadline passes.
template <typename F>
bool Eventually(F done) {
  const auto deadline = Clock::now() + kDeadline;
  while (!done()) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

std::vector<std::string> Ops(const RecoveredSession& log) {
  std::vector<std::string> out;
  for (const std::string_view stored : log.records) {
    const json r = DecodeStoredRecord(stored);
    out.push_back(r["op"].get<std::string>() + std::to_string(r.value("i", 0)));
  }
  return out;
}

class StoreTest : public ::testing::TestWithParam<FsyncPolicy> {
 protected:
  StoreOptions Options() const {
    StoreOptions options;
    options.dir = (dir_.path() / "data").string();
    options.fsync = GetParam();
    options.fsync_interval_ms = 5;
    options.segment_bytes = segment_bytes_;
    return options;
  }
  fs::path Data() const { return dir_.path() / "data"; }
  fs::path SessionFilePath(int n) const {
    return Data() / "sessions" / ("s-" + std::to_string(n) + ".snap");
  }
  std::vector<fs::path> Segments() const {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(Data() / "wal")) {
      out.push_back(e.path());
    }
    std::sort(out.begin(), out.end());
    return out;
  }
  // A session "s-<n>" with a create and `updates` updates, acknowledged.
  std::shared_ptr<DurableLog> WriteSession(Store& store, int n, int updates) {
    std::shared_ptr<DurableLog> log =
        store.OpenSession("s-" + std::to_string(n));
    Acks acks;
    log->Append(Rec("create", 0), acks.Make(0));
    for (int i = 1; i <= updates; ++i) {
      log->Append(Rec("update", i), acks.Make(i));
    }
    EXPECT_TRUE(acks.AwaitTotal(updates + 1));
    return log;
  }

  TempDir dir_;
  std::uint64_t segment_bytes_ = 1 << 20;
};

TEST_P(StoreTest, CreatesItsDirectories) {
  Store store(Options());
  for (const char* d : {"wal", "sessions", "jobs", "quarantine"}) {
    EXPECT_TRUE(fs::is_directory(Data() / d)) << d;
  }
  const StoreRecovery empty = store.Recover();
  EXPECT_TRUE(empty.sessions.empty());
  EXPECT_EQ(empty.next_session, 1u);
  EXPECT_EQ(Segments().size(), 1u);  // the new segment
}

TEST_P(StoreTest, AcknowledgesEachAppendOnceThenRecoversInOrder) {
  {
    Store store(Options());
    store.Recover();
    std::shared_ptr<DurableLog> a = store.OpenSession("s-1");
    std::shared_ptr<DurableLog> b = store.OpenSession("s-2");
    Acks acks;
    a->Append(Rec("create", 0), acks.Make(0));
    b->Append(Rec("create", 0), acks.Make(1));
    for (int i = 1; i <= 20; ++i) {
      (i % 2 == 0 ? a : b)->Append(Rec("update", i), acks.Make(i + 1));
    }
    ASSERT_TRUE(acks.AwaitTotal(22));
    for (int i = 0; i < 22; ++i) {
      EXPECT_EQ(acks.count(i), 1) << i;
      EXPECT_FALSE(acks.failed(i)) << i;
      // Batch acknowledges on the commit thread, the others at once.
      EXPECT_EQ(acks.thread(i) == std::this_thread::get_id(),
                GetParam() != FsyncPolicy::kBatch)
          << i;
    }
    EXPECT_EQ(a->records(), 11u);
    EXPECT_EQ(store.stats().commit_acks, 22u);
    EXPECT_EQ(store.stats().wal.written_lsn, 22u);
    store.Stop();
  }
  Store store(Options());
  StoreRecovery recovered = store.Recover();
  ASSERT_EQ(recovered.sessions.size(), 2u);
  EXPECT_EQ(recovered.next_session, 3u);
  EXPECT_EQ(recovered.sessions[0].name, "s-1");
  std::vector<std::string> expected = {"create0"};
  for (int i = 2; i <= 20; i += 2)
    expected.push_back("update" + std::to_string(i));
  EXPECT_EQ(Ops(recovered.sessions[0]), expected);
  EXPECT_EQ(recovered.sessions[0].log->records(), 11u);
  EXPECT_EQ(recovered.sessions[1].records.size(), 11u);
  // Appends continue after the restart, with lsns above the old ones.
  Acks acks;
  recovered.sessions[1].log->Append(Rec("update", 99), acks.Make(0));
  ASSERT_TRUE(acks.AwaitTotal(1));
  EXPECT_EQ(store.stats().wal.written_lsn, 23u);
}

TEST_P(StoreTest, ASnapshotCoversTheSessionsRecordsBeforeIt) {
  {
    Store store(Options());
    store.Recover();
    std::shared_ptr<DurableLog> a = WriteSession(store, 1, 5);
    WriteSession(store, 2, 3);
    a->Rewrite(Rec("snapshot", 5));
    EXPECT_EQ(a->records(), 1u);
    Acks acks;
    a->Append(Rec("update", 6), acks.Make(0));
    ASSERT_TRUE(acks.AwaitTotal(1));
    EXPECT_EQ(a->records(), 2u);
  }
  Store store(Options());
  const StoreRecovery recovered = store.Recover();
  ASSERT_EQ(recovered.sessions.size(), 2u);
  EXPECT_EQ(Ops(recovered.sessions[0]),
            (std::vector<std::string>{"snapshot5", "update6"}));
  EXPECT_EQ(recovered.sessions[1].records.size(), 4u);
}

TEST_P(StoreTest, TombstonesAreNotRecoveredButKeepTheirNumber) {
  {
    Store store(Options());
    store.Recover();
    WriteSession(store, 1, 2);
    WriteSession(store, 7, 2)->Rewrite(json{{"op", "closed"}}.dump());
  }
  Store store(Options());
  const StoreRecovery recovered = store.Recover();
  ASSERT_EQ(recovered.sessions.size(), 1u);
  EXPECT_EQ(recovered.sessions[0].name, "s-1");
  EXPECT_EQ(recovered.next_session, 8u);
}

// Rolled segments are folded into the session files and deleted; what a
// restart reads is the same.
TEST_P(StoreTest, FoldingRetiresOldSegmentsAndKeepsEveryRecord) {
  segment_bytes_ = 4096;
  {
    Store store(Options());
    store.Recover();
    std::vector<std::shared_ptr<DurableLog>> logs;
    for (int n = 1; n <= 3; ++n) logs.push_back(WriteSession(store, n, 0));
    Acks acks;
    for (int i = 1; i <= 120; ++i) {
      logs[i % 3]->Append(Rec("update", i), acks.Make(i - 1));
    }
    ASSERT_TRUE(acks.AwaitTotal(120));
    logs[0]->Rewrite(Rec("snapshot", 120));
    store.FoldClosedSegments();
    EXPECT_EQ(store.stats().wal.segments, 1u);
    EXPECT_GE(store.stats().folded_segments, 1u);
    EXPECT_EQ(Segments().size(), 1u);
    for (int n = 1; n <= 3; ++n) EXPECT_TRUE(fs::exists(SessionFilePath(n)));
    // The session file and the WAL together: every record of s-2.
    const std::vector<std::string> s2 =
        store.ReadRecords(LogKind::kSession, "s-2");
    EXPECT_EQ(s2.size(), 41u);
  }
  Store store(Options());
  const StoreRecovery recovered = store.Recover();
  ASSERT_EQ(recovered.sessions.size(), 3u);
  EXPECT_EQ(Ops(recovered.sessions[0]),
            (std::vector<std::string>{"snapshot120"}));
  std::vector<std::string> expected = {"create0"};
  for (int i = 1; i <= 120; i += 3)
    expected.push_back("update" + std::to_string(i));
  EXPECT_EQ(Ops(recovered.sessions[1]), expected);
  EXPECT_EQ(recovered.sessions[2].records.size(), 41u);
}

TEST_P(StoreTest, TornTailOfTheNewestSegmentIsCutAndReported) {
  {
    Store store(Options());
    store.Recover();
    WriteSession(store, 1, 4);
  }
  const std::string frame =
      FrameRecord(EncodeWalPayload(6, 1, Rec("update", 5)));
  AppendBytes(Segments().back(), frame.substr(0, frame.size() - 3));
  {
    Store store(Options());
    StoreRecovery recovered = store.Recover();
    ASSERT_EQ(recovered.torn.size(), 1u);
    EXPECT_EQ(recovered.torn[0].rfind("wal/", 0), 0u) << recovered.torn[0];
    ASSERT_EQ(recovered.sessions.size(), 1u);
    EXPECT_EQ(recovered.sessions[0].records.size(), 5u);
    Acks acks;
    recovered.sessions[0].log->Append(Rec("update", 5), acks.Make(0));
    ASSERT_TRUE(acks.AwaitTotal(1));
  }
  Store store(Options());
  const StoreRecovery recovered = store.Recover();
  EXPECT_TRUE(recovered.torn.empty());
  EXPECT_TRUE(recovered.quarantined.empty());
  EXPECT_EQ(recovered.sessions[0].records.size(), 6u);
}

// Segments written by hand: lsn 1-4 | 5-8 (damaged) | 9.
TEST_P(StoreTest, MidSegmentDamageQuarantinesTheSessionsThatNeedItOrLater) {
  fs::create_directories(Data() / "wal");
  const auto segment =
      [&](std::uint64_t first,
          std::vector<std::pair<std::uint64_t, std::string>> records) {
        std::vector<std::string> payloads;
        std::uint64_t lsn = first;
        for (const auto& [session, op] : records) {
          payloads.push_back(EncodeWalPayload(lsn++, session, Rec(op, 0)));
        }
        LogWriter::Create(Data() / "wal" / Wal::SegmentName(first), payloads,
                          false, kWalSegmentVersion);
      };
  segment(1, {{1, "create"}, {2, "create"}, {1, "update"}, {2, "update"}});
  segment(5, {{3, "create"}, {1, "update"}, {3, "update"}, {3, "update"}});
  segment(9, {{4, "create"}});
  {
    const fs::path damaged = Data() / "wal" / Wal::SegmentName(5);
    std::string bytes = ReadBytes(damaged);
    const LogContents good = ParseLog(bytes, "x", kWalSegmentVersion);
    ASSERT_EQ(good.records.size(), 4u);
    // Into record lsn 7 (s-3's), which is followed by a good one.
    bytes[kLogHeaderBytes + 2 * kRecordHeaderBytes + good.records[0].size() +
          good.records[1].size() + kRecordHeaderBytes + 3] ^= 0x40;
    WriteBytes(damaged, bytes);
  }
  {
    Store store(Options());
    const StoreRecovery recovered = store.Recover();
    ASSERT_EQ(recovered.sessions.size(), 1u);
    EXPECT_EQ(recovered.sessions[0].name, "s-2");
    EXPECT_EQ(recovered.sessions[0].records.size(), 2u);
    std::vector<std::string> names;
    for (const std::string& q : recovered.quarantined) {
      names.push_back(q.substr(0, q.find(':')));
    }
    EXPECT_EQ(names, (std::vector<std::string>{"wal/" + Wal::SegmentName(5),
                                               "s-1", "s-3", "s-4"}));
    EXPECT_EQ(store.quarantined().size(), 4u);
    EXPECT_EQ(recovered.next_session, 5u);
    const fs::path q = Data() / "quarantine";
    EXPECT_TRUE(fs::exists(q / ("wal-" + Wal::SegmentName(5))));
    EXPECT_TRUE(fs::exists(q / ("wal-" + Wal::SegmentName(9))));
    // s-1's records from before the damaged segment are kept aside.
    EXPECT_EQ(
        ReadLogFile(q / "s-1.wal-records", kSessionFileVersion).records.size(),
        2u);
    // Left in wal/: segment 1 (closed; the background fold Recover wakes
    // may already have folded it) and the new one.
    EXPECT_FALSE(fs::exists(Data() / "wal" / Wal::SegmentName(5)));
    EXPECT_FALSE(fs::exists(Data() / "wal" / Wal::SegmentName(9)));
    EXPECT_LE(Segments().size(), 2u);
    store.FoldClosedSegments();
    EXPECT_EQ(Segments().size(), 1u);
  }
  // Once set aside, they are not reported again; the ids stay taken.
  Store store(Options());
  const StoreRecovery recovered = store.Recover();
  EXPECT_TRUE(recovered.quarantined.empty());
  ASSERT_EQ(recovered.sessions.size(), 1u);
  EXPECT_EQ(recovered.sessions[0].records.size(), 2u);
  EXPECT_EQ(recovered.next_session, 5u);
}

TEST_P(StoreTest, DamagedSessionFileQuarantinesThatSessionOnly) {
  segment_bytes_ = 4096;
  {
    Store store(Options());
    store.Recover();
    WriteSession(store, 1, 100);
    WriteSession(store, 2, 100);
    store.FoldClosedSegments();
  }
  ASSERT_TRUE(fs::exists(SessionFilePath(1)));
  std::string bytes = ReadBytes(SessionFilePath(1));
  bytes[kLogHeaderBytes + 12] ^= 0x01;  // the first record
  WriteBytes(SessionFilePath(1), bytes);
  Store store(Options());
  const StoreRecovery recovered = store.Recover();
  ASSERT_EQ(recovered.sessions.size(), 1u);
  EXPECT_EQ(recovered.sessions[0].name, "s-2");
  EXPECT_EQ(recovered.sessions[0].records.size(), 101u);
  ASSERT_EQ(recovered.quarantined.size(), 1u);
  EXPECT_EQ(recovered.quarantined[0].rfind("s-1: damaged at", 0), 0u)
      << recovered.quarantined[0];
  EXPECT_TRUE(fs::exists(Data() / "quarantine" / "s-1.snap"));
  EXPECT_EQ(recovered.next_session, 3u);
}

// Session logs of the format before the WAL become session files; damaged
// ones are quarantined as before.
TEST_P(StoreTest, MigratesSessionLogsFromBeforeTheWal) {
  fs::create_directories(Data() / "sessions");
  const std::vector<std::string> s1 = {Rec("create", 0), Rec("update", 1),
                                       Rec("update", 2)};
  LogWriter::Create(Data() / "sessions" / "s-1.log", s1, false);
  const std::vector<std::string> s4 = {json{{"op", "closed"}}.dump()};
  LogWriter::Create(Data() / "sessions" / "s-4.log", s4, false);
  LogWriter::Create(Data() / "sessions" / "s-5.log", s1, false);
  std::string damaged = ReadBytes(Data() / "sessions" / "s-5.log");
  damaged[kLogHeaderBytes + kRecordHeaderBytes + 2] ^= 0x01;
  WriteBytes(Data() / "sessions" / "s-5.log", damaged);
  {
    Store store(Options());
    StoreRecovery recovered = store.Recover();
    EXPECT_EQ(recovered.migrated, 2u);
    ASSERT_EQ(recovered.sessions.size(), 1u);
    EXPECT_EQ(Ops(recovered.sessions[0]),
              (std::vector<std::string>{"create0", "update1", "update2"}));
    ASSERT_EQ(recovered.quarantined.size(), 1u);
    EXPECT_EQ(recovered.quarantined[0].rfind("s-5: ", 0), 0u);
    EXPECT_EQ(recovered.next_session, 6u);
    EXPECT_FALSE(fs::exists(Data() / "sessions" / "s-1.log"));
    EXPECT_FALSE(fs::exists(Data() / "sessions" / "s-4.log"));
    EXPECT_TRUE(fs::exists(SessionFilePath(1)));
    EXPECT_TRUE(fs::exists(Data() / "quarantine" / "s-5.log"));
    Acks acks;
    recovered.sessions[0].log->Append(Rec("update", 3), acks.Make(0));
    ASSERT_TRUE(acks.AwaitTotal(1));
  }
  Store store(Options());
  const StoreRecovery recovered = store.Recover();
  EXPECT_EQ(recovered.migrated, 0u);
  ASSERT_EQ(recovered.sessions.size(), 1u);
  EXPECT_EQ(
      Ops(recovered.sessions[0]),
      (std::vector<std::string>{"create0", "update1", "update2", "update3"}));
  EXPECT_EQ(recovered.next_session, 6u);
}

TEST_P(StoreTest, LeftoversOfInterruptedWritesAreRemoved) {
  {
    Store store(Options());
    store.Recover();
    WriteSession(store, 1, 1)->Rewrite(Rec("snapshot", 1));
  }
  WriteBytes(Data() / "sessions" / "s-1.snap.tmp", "half a snapshot");
  WriteBytes(Data() / "jobs" / "j-1.log.tmp", "half");
  Store store(Options());
  const StoreRecovery recovered = store.Recover();
  ASSERT_EQ(recovered.sessions.size(), 1u);
  EXPECT_EQ(Ops(recovered.sessions[0]),
            (std::vector<std::string>{"snapshot1"}));
  EXPECT_FALSE(fs::exists(Data() / "sessions" / "s-1.snap.tmp"));
  EXPECT_FALSE(fs::exists(Data() / "jobs" / "j-1.log.tmp"));
}

TEST_P(StoreTest, JobLogsStayFilesOfTheirOwn) {
  {
    Store store(Options());
    store.Recover();
    std::shared_ptr<DurableLog> job = store.CreateJobLog("j-2", Rec("spec", 0));
    Acks acks;
    job->Append(Rec("checkpoint", 1), acks.Make(0));
    ASSERT_TRUE(acks.AwaitTotal(1));
    EXPECT_EQ(acks.thread(0), std::this_thread::get_id());
    EXPECT_EQ(store.ReadRecords(LogKind::kJob, "j-2").size(), 2u);
    store.Quarantine(LogKind::kJob, "j-2", "test");
    EXPECT_TRUE(fs::exists(Data() / "quarantine" / "j-2.log"));
  }
  Store store(Options());
  const StoreRecovery recovered = store.Recover();
  EXPECT_TRUE(recovered.jobs.empty());
  EXPECT_EQ(recovered.next_job, 3u);
}

TEST_P(StoreTest, QuarantineSetsASessionsRecordsAside) {
  {
    Store store(Options());
    store.Recover();
    WriteSession(store, 1, 3);
    WriteSession(store, 2, 3);
  }
  {
    Store store(Options());
    ASSERT_EQ(store.Recover().sessions.size(), 2u);
    store.Quarantine(LogKind::kSession, "s-1", "replay failed: test");
    EXPECT_EQ(store.quarantined(),
              std::vector<std::string>{"s-1: replay failed: test"});
    // In its session file or in the WAL, depending on whether the old
    // segment was folded already: 4 records in all are set aside.
    std::size_t aside = 0;
    for (const char* file : {"s-1.snap", "s-1.wal-records"}) {
      const fs::path path = Data() / "quarantine" / file;
      if (fs::exists(path)) {
        aside += ReadLogFile(path, kSessionFileVersion).records.size();
      }
    }
    EXPECT_EQ(aside, 4u);
  }
  Store store(Options());
  const StoreRecovery recovered = store.Recover();
  ASSERT_EQ(recovered.sessions.size(), 1u);
  EXPECT_EQ(recovered.sessions[0].name, "s-2");
  EXPECT_TRUE(recovered.quarantined.empty());
}

INSTANTIATE_TEST_SUITE_P(
    Policies, StoreTest,
    ::testing::Values(FsyncPolicy::kAlways, FsyncPolicy::kBatch,
                      FsyncPolicy::kInterval, FsyncPolicy::kNone),
    [](const auto& info) { return std::string(FsyncPolicyName(info.param)); });

// With interval the reply does not wait for a sync: the background thread
// makes the WAL durable soon after, and Stop syncs what is left.
TEST(IntervalStoreTest, AcknowledgesAtOnceAndSyncsInTheBackground) {
  TempDir dir;
  StoreOptions options;
  options.dir = (dir.path() / "data").string();
  options.fsync = FsyncPolicy::kInterval;
  options.fsync_interval_ms = 1;
  Store store(options);
  store.Recover();
  std::shared_ptr<DurableLog> log = store.OpenSession("s-1");
  Acks acks;
  log->Append(Rec("create", 0), acks.Make(0));
  EXPECT_EQ(acks.count(0), 1);  // before Append returned
  EXPECT_EQ(acks.thread(0), std::this_thread::get_id());
  ASSERT_TRUE(Eventually([&] { return store.stats().wal.synced_lsn >= 1; }));
  EXPECT_GE(store.stats().commit_rounds, 1u);
  for (int i = 1; i <= 5; ++i) log->Append(Rec("update", i), acks.Make(i));
  store.Stop();
  EXPECT_EQ(store.stats().wal.synced_lsn, 6u);
}

TEST(StoreOptionsTest, Validate) {
  StoreOptions options;
  EXPECT_EQ(options.Validate(), "");
  EXPECT_EQ(options.fsync_interval_ms, 1000);
  options.compact_records = 1;
  EXPECT_NE(options.Validate(), "");
  options = StoreOptions{};
  options.fsync_interval_ms = 0;
  EXPECT_NE(options.Validate(), "");
  options = StoreOptions{};
  options.segment_bytes = 100;
  EXPECT_NE(options.Validate(), "");
}

TEST(DisabledStoreTest, StoresNothing) {
  Store store(StoreOptions{});
  EXPECT_FALSE(store.enabled());
  const StoreRecovery recovered = store.Recover();
  EXPECT_TRUE(recovered.sessions.empty());
  EXPECT_EQ(recovered.next_session, 1u);
  store.Stop();
}

}  // namespace
}  // namespace sigmad::server
