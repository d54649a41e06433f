// The durable store: logs per session and job, acknowledgement under each
// fsync policy, recovery (torn tails, quarantine, tombstones, ids), and the
// group committer.
#include "store.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "group_commit.h"
#include "record_log.h"
#include "sigmad/error.h"
#include "temp_dir.h"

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

std::vector<json> Parsed(const std::vector<std::string>& records) {
  std::vector<json> out;
  for (const std::string& r : records) out.push_back(json::parse(r));
  return out;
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

class StoreTest : public ::testing::TestWithParam<FsyncPolicy> {
 protected:
  StoreOptions Options() const {
    StoreOptions options;
    options.dir = dir_.path().string();
    options.fsync = GetParam();
    return options;
  }
  fs::path SessionPath(const std::string& name) const {
    return dir_.path() / "sessions" / (name + ".log");
  }
  fs::path QuarantinePath(const std::string& file) const {
    return dir_.path() / "quarantine" / file;
  }
  // A session log with a create record and `updates` update records.
  void WriteSession(Store& store, const std::string& name, int updates) {
    std::shared_ptr<DurableLog> log =
        store.Create(LogKind::kSession, name, Rec("create", 0));
    Acks acks;
    for (int i = 1; i <= updates; ++i)
      log->Append(Rec("update", i), acks.Make(i));
    ASSERT_TRUE(acks.AwaitTotal(static_cast<std::size_t>(updates)));
  }
  // Flips a byte inside the payload of the log's second record (of three
  // or more): damage in the middle of the file.
  void DamageMiddle(const fs::path& path) {
    std::string bytes = ReadBytes(path);
    const LogContents log = ParseLog(bytes, path.string());
    ASSERT_GE(log.records.size(), 3u);
    const std::size_t second = kLogHeaderBytes + kRecordHeaderBytes +
                               log.records[0].size() + kRecordHeaderBytes + 2;
    bytes[second] ^= 0x20;
    WriteBytes(path, bytes);
    ASSERT_TRUE(ParseLog(bytes, path.string()).corruption);
  }

  TempDir dir_;
};

TEST_P(StoreTest, CreatesItsDirectories) {
  Store store(Options());
  EXPECT_TRUE(store.enabled());
  EXPECT_TRUE(fs::is_directory(dir_.path() / "sessions"));
  EXPECT_TRUE(fs::is_directory(dir_.path() / "jobs"));
  EXPECT_TRUE(fs::is_directory(dir_.path() / "quarantine"));
  const StoreRecovery empty = store.Recover();
  EXPECT_TRUE(empty.sessions.empty());
  EXPECT_TRUE(empty.jobs.empty());
  EXPECT_EQ(empty.next_session, 1u);
  EXPECT_EQ(empty.next_job, 1u);
}

TEST_P(StoreTest, AcknowledgesEachAppendOnceThenRecoversInOrder) {
  constexpr int kAppends = 40;
  {
    Store store(Options());
    std::shared_ptr<DurableLog> log =
        store.Create(LogKind::kSession, "s-1", Rec("create", 0));
    EXPECT_EQ(log->records(), 1u);
    // Durable at once: the file holds the first record.
    EXPECT_EQ(ReadLogFile(SessionPath("s-1")).records.size(), 1u);
    Acks acks;
    for (int i = 1; i <= kAppends; ++i) {
      log->Append(Rec("update", i), acks.Make(i));
      if (GetParam() != FsyncPolicy::kBatch) {
        // Synchronous: acknowledged before Append returns.
        EXPECT_EQ(acks.count(i), 1) << i;
      }
    }
    EXPECT_EQ(log->records(), 1u + kAppends);
    ASSERT_TRUE(acks.AwaitTotal(kAppends));
    store.Stop();  // nothing more can come after this
    for (int i = 1; i <= kAppends; ++i) {
      EXPECT_EQ(acks.count(i), 1) << i;
      EXPECT_FALSE(acks.failed(i)) << i;
      if (GetParam() == FsyncPolicy::kBatch) {
        EXPECT_NE(acks.thread(i), std::this_thread::get_id())
            << "batch acknowledgements run on the commit thread";
      } else {
        EXPECT_EQ(acks.thread(i), std::this_thread::get_id());
      }
    }
    std::vector<int> expected_order;
    for (int i = 1; i <= kAppends; ++i) expected_order.push_back(i);
    EXPECT_EQ(acks.order(), expected_order);
    if (GetParam() == FsyncPolicy::kBatch) {
      const GroupCommitStats stats = store.commit_stats();
      EXPECT_EQ(stats.acks, static_cast<std::uint64_t>(kAppends));
      EXPECT_GE(stats.rounds, 1u);
      EXPECT_EQ(stats.syncs, stats.rounds);  // one log: one sync per round
    } else {
      EXPECT_EQ(store.commit_stats().acks, 0u);
    }
    EXPECT_EQ(log->bytes(), fs::file_size(SessionPath("s-1")));
  }
  std::vector<json> expected = {json::parse(Rec("create", 0))};
  for (int i = 1; i <= kAppends; ++i) {
    expected.push_back(json::parse(Rec("update", i)));
  }
  {
    Store store(Options());
    StoreRecovery recovered = store.Recover();
    ASSERT_EQ(recovered.sessions.size(), 1u);
    EXPECT_EQ(recovered.sessions[0].name, "s-1");
    EXPECT_EQ(recovered.sessions[0].records, expected);
    EXPECT_EQ(recovered.next_session, 2u);
    EXPECT_TRUE(recovered.torn.empty());
    EXPECT_TRUE(recovered.quarantined.empty());
    // Appends continue the recovered log.
    std::shared_ptr<DurableLog> log = recovered.sessions[0].log;
    ASSERT_NE(log, nullptr);
    EXPECT_EQ(log->records(), expected.size());
    Acks acks;
    log->Append(Rec("update", 99), acks.Make(0));
    ASSERT_TRUE(acks.AwaitTotal(1));
    expected.push_back(json::parse(Rec("update", 99)));
  }
  Store store(Options());
  StoreRecovery recovered = store.Recover();
  ASSERT_EQ(recovered.sessions.size(), 1u);
  EXPECT_EQ(recovered.sessions[0].records, expected);
}

TEST_P(StoreTest, RecoversSessionsAndJobsByNumber) {
  {
    Store store(Options());
    for (const char* name : {"s-10", "s-2", "s-1"}) {
      WriteSession(store, name, 2);
    }
    store.Create(LogKind::kJob, "j-4", Rec("spec", 0));
    store.Create(LogKind::kJob, "j-12", Rec("spec", 0));
    // Not logs of the store: ignored.
    WriteBytes(dir_.path() / "sessions" / "notes.txt", "hello");
    WriteBytes(dir_.path() / "sessions" / "s-x.log", "hello");
    WriteBytes(dir_.path() / "sessions" / "j-99.log", "hello");
  }
  Store store(Options());
  const StoreRecovery recovered = store.Recover();
  std::vector<std::string> sessions;
  for (const RecoveredLog& log : recovered.sessions) {
    sessions.push_back(log.name);
  }
  EXPECT_EQ(sessions, (std::vector<std::string>{"s-1", "s-2", "s-10"}));
  ASSERT_EQ(recovered.jobs.size(), 2u);
  EXPECT_EQ(recovered.jobs[0].name, "j-4");
  EXPECT_EQ(recovered.jobs[1].name, "j-12");
  EXPECT_EQ(recovered.next_session, 11u);
  EXPECT_EQ(recovered.next_job, 13u);
  EXPECT_TRUE(recovered.quarantined.empty());
}

TEST_P(StoreTest, TornTailIsCutAndReported) {
  {
    Store store(Options());
    WriteSession(store, "s-1", 3);
    WriteSession(store, "s-2", 3);
  }
  const std::uint64_t good = fs::file_size(SessionPath("s-1"));
  // A record cut short by a crash, and zeros a file system may leave.
  AppendBytes(SessionPath("s-1"), FrameRecord(Rec("update", 4)).substr(0, 13));
  AppendBytes(SessionPath("s-2"), std::string(64, '\0'));
  {
    Store store(Options());
    StoreRecovery recovered = store.Recover();
    EXPECT_EQ(recovered.torn, (std::vector<std::string>{"s-1", "s-2"}));
    EXPECT_TRUE(recovered.quarantined.empty());
    ASSERT_EQ(recovered.sessions.size(), 2u);
    EXPECT_EQ(recovered.sessions[0].records.size(), 4u);
    EXPECT_EQ(recovered.sessions[1].records.size(), 4u);
    // The tail is gone from the file; appends follow the good records.
    EXPECT_EQ(fs::file_size(SessionPath("s-1")), good);
    Acks acks;
    recovered.sessions[0].log->Append(Rec("update", 5), acks.Make(0));
    ASSERT_TRUE(acks.AwaitTotal(1));
  }
  Store store(Options());
  const StoreRecovery recovered = store.Recover();
  EXPECT_TRUE(recovered.torn.empty());
  ASSERT_EQ(recovered.sessions.size(), 2u);
  ASSERT_EQ(recovered.sessions[0].records.size(), 5u);
  EXPECT_EQ(recovered.sessions[0].records[4], json::parse(Rec("update", 5)));
}

TEST_P(StoreTest, MidFileCorruptionQuarantinesThatLogOnly) {
  {
    Store store(Options());
    WriteSession(store, "s-1", 3);
    WriteSession(store, "s-3", 3);
    WriteSession(store, "s-5", 3);  // the highest number is the damaged one
  }
  DamageMiddle(SessionPath("s-5"));
  {
    Store store(Options());
    const StoreRecovery recovered = store.Recover();
    ASSERT_EQ(recovered.sessions.size(), 2u);
    EXPECT_EQ(recovered.sessions[0].name, "s-1");
    EXPECT_EQ(recovered.sessions[1].name, "s-3");
    EXPECT_EQ(recovered.sessions[1].records.size(), 4u);
    ASSERT_EQ(recovered.quarantined.size(), 1u);
    EXPECT_EQ(recovered.quarantined[0].rfind("s-5: ", 0), 0u)
        << recovered.quarantined[0];
    EXPECT_EQ(store.quarantined(), recovered.quarantined);
    EXPECT_TRUE(recovered.torn.empty());
    EXPECT_FALSE(fs::exists(SessionPath("s-5")));
    EXPECT_TRUE(fs::exists(QuarantinePath("s-5.log")));
    EXPECT_EQ(recovered.next_session, 6u);
  }
  // Quarantined numbers stay taken after the file left sessions/; a second
  // damaged log of the same name does not overwrite the first one.
  {
    Store store(Options());
    WriteSession(store, "s-5", 3);
  }
  DamageMiddle(SessionPath("s-5"));
  {
    Store store(Options());
    const StoreRecovery recovered = store.Recover();
    EXPECT_EQ(recovered.sessions.size(), 2u);
    EXPECT_EQ(recovered.quarantined.size(), 1u);
    EXPECT_TRUE(fs::exists(QuarantinePath("s-5.log")));
    EXPECT_TRUE(fs::exists(QuarantinePath("s-5.log.1")));
    EXPECT_EQ(recovered.next_session, 6u);
  }
  Store store(Options());
  const StoreRecovery recovered = store.Recover();
  EXPECT_EQ(recovered.sessions.size(), 2u);
  EXPECT_TRUE(recovered.quarantined.empty());
  EXPECT_TRUE(store.quarantined().empty());
  EXPECT_EQ(recovered.next_session, 6u);
}

TEST_P(StoreTest, UnreadableLogsAreQuarantined) {
  {
    Store store(Options());
    WriteSession(store, "s-1", 1);
    WriteSession(store, "s-2", 1);
    WriteSession(store, "s-3", 1);
    store.Create(LogKind::kJob, "j-1", "this is not JSON");
  }
  std::string bytes = ReadBytes(SessionPath("s-2"));
  bytes[0] = 'X';  // bad magic
  WriteBytes(SessionPath("s-2"), bytes);
  Store store(Options());
  const StoreRecovery recovered = store.Recover();
  ASSERT_EQ(recovered.sessions.size(), 2u);
  EXPECT_EQ(recovered.sessions[0].name, "s-1");
  EXPECT_EQ(recovered.sessions[1].name, "s-3");
  EXPECT_TRUE(recovered.jobs.empty());
  ASSERT_EQ(recovered.quarantined.size(), 2u);
  EXPECT_EQ(recovered.quarantined[0].rfind("s-2: ", 0), 0u);
  EXPECT_EQ(recovered.quarantined[1].rfind("j-1: ", 0), 0u);
  EXPECT_TRUE(fs::exists(QuarantinePath("s-2.log")));
  EXPECT_TRUE(fs::exists(QuarantinePath("j-1.log")));
  EXPECT_EQ(recovered.next_session, 4u);
  EXPECT_EQ(recovered.next_job, 2u);
}

TEST_P(StoreTest, RewriteReplacesTheLogByOneRecord) {
  {
    Store store(Options());
    std::shared_ptr<DurableLog> log =
        store.Create(LogKind::kSession, "s-1", Rec("create", 0));
    Acks acks;
    for (int i = 1; i <= 10; ++i) log->Append(Rec("update", i), acks.Make(i));
    ASSERT_TRUE(acks.AwaitTotal(10));
    EXPECT_EQ(log->records(), 11u);
    log->Rewrite(Rec("snapshot", 10));
    EXPECT_EQ(log->records(), 1u);
    EXPECT_FALSE(log->broken());
    EXPECT_EQ(ReadLogFile(SessionPath("s-1")).records,
              std::vector<std::string>{Rec("snapshot", 10)});
    EXPECT_FALSE(fs::exists(SessionPath("s-1").string() + ".tmp"));
    log->Append(Rec("update", 11), acks.Make(11));
    ASSERT_TRUE(acks.AwaitTotal(11));
    EXPECT_EQ(log->records(), 2u);
    EXPECT_EQ(log->bytes(), fs::file_size(SessionPath("s-1")));
  }
  Store store(Options());
  const StoreRecovery recovered = store.Recover();
  ASSERT_EQ(recovered.sessions.size(), 1u);
  EXPECT_EQ(recovered.sessions[0].records,
            Parsed({Rec("snapshot", 10), Rec("update", 11)}));
  EXPECT_EQ(recovered.sessions[0].log->records(), 2u);
}

TEST_P(StoreTest, TombstonesAreNotRecoveredButKeepTheirNumber) {
  {
    Store store(Options());
    WriteSession(store, "s-1", 2);
    std::shared_ptr<DurableLog> closed =
        store.Create(LogKind::kSession, "s-7", Rec("create", 0));
    closed->Rewrite(json{{"op", "closed"}, {"id", "s-7"}}.dump());
  }
  for (int restart = 0; restart < 2; ++restart) {
    Store store(Options());
    const StoreRecovery recovered = store.Recover();
    ASSERT_EQ(recovered.sessions.size(), 1u);
    EXPECT_EQ(recovered.sessions[0].name, "s-1");
    EXPECT_EQ(recovered.next_session, 8u);
    EXPECT_TRUE(recovered.quarantined.empty());
    EXPECT_TRUE(fs::exists(SessionPath("s-7")));
  }
}

TEST_P(StoreTest, LeftoversOfInterruptedWritesAreRemoved) {
  {
    Store store(Options());
    WriteSession(store, "s-1", 2);
  }
  // A rewrite that never reached its rename, and a log created whose first
  // record never made it (header only: never acknowledged).
  WriteBytes(SessionPath("s-1").string() + ".tmp", "half a snapshot");
  LogWriter::Create(SessionPath("s-4"), {}, false);
  {
    Store store(Options());
    const StoreRecovery recovered = store.Recover();
    ASSERT_EQ(recovered.sessions.size(), 1u);
    EXPECT_EQ(recovered.sessions[0].records.size(), 3u);
    EXPECT_TRUE(recovered.quarantined.empty());
    EXPECT_FALSE(fs::exists(SessionPath("s-1").string() + ".tmp"));
    EXPECT_FALSE(fs::exists(SessionPath("s-4")));
    EXPECT_EQ(recovered.next_session, 5u);
  }
  std::vector<fs::path> left;
  for (const auto& entry : fs::directory_iterator(dir_.path() / "sessions")) {
    left.push_back(entry.path());
  }
  EXPECT_EQ(left, std::vector<fs::path>{SessionPath("s-1")});
}

TEST_P(StoreTest, ExplicitQuarantineMovesTheLogAside) {
  Store store(Options());
  WriteSession(store, "s-1", 1);
  store.Quarantine(LogKind::kSession, "s-1", "replay failed: test");
  EXPECT_FALSE(fs::exists(SessionPath("s-1")));
  EXPECT_TRUE(fs::exists(QuarantinePath("s-1.log")));
  EXPECT_EQ(store.quarantined(),
            std::vector<std::string>{"s-1: replay failed: test"});
  Store again(Options());
  EXPECT_EQ(again.Recover().next_session, 2u);
}

INSTANTIATE_TEST_SUITE_P(Policies, StoreTest,
                         ::testing::Values(FsyncPolicy::kAlways,
                                           FsyncPolicy::kBatch,
                                           FsyncPolicy::kNone),
                         [](const auto& info) {
                           return std::string(FsyncPolicyName(info.param));
                         });

TEST(StoreOptionsTest, Validate) {
  StoreOptions options;
  EXPECT_EQ(options.Validate(), "");
  options.compact_records = 1;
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

// A record written but not made durable (its fdatasync failed) must stop
// the log like a failed write does: PROTOCOL.md says the session then
// takes no more changes, and after a failed fsync Linux may drop the dirty
// pages, so a later sync that succeeds proves nothing.
//
// Once a bug (kBatch), kept as a regression test: DurableLog::Append hands the
// ack to the group committer, and a failed sync only reaches the ack: broken_
// stays false, and the log (and the session) go on accepting appends. kAlways
// sets broken_.
class FailedSyncTest : public ::testing::TestWithParam<FsyncPolicy> {};

TEST_P(FailedSyncTest, BreaksTheLog) {
  TempDir dir;
  StoreOptions options;
  options.dir = (dir.path() / "data").string();
  options.fsync = GetParam();
  Store store(options);
  // A log whose writes succeed and whose fdatasync fails (EINVAL): a FIFO
  // with a reader.
  const fs::path fifo = dir.path() / "fifo.log";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(reader, 0);
  std::shared_ptr<LogWriter> writer = LogWriter::Create(fifo, {}, false);
  ASSERT_THROW(writer->Sync(), IoError);
  DurableLog log(store, writer, 0);
  Acks acks;
  bool thrown = false;
  try {
    log.Append(Rec("update", 1), acks.Make(0));
  } catch (const IoError&) {
    thrown = true;  // kAlways: the sync fails inside Append
  }
  if (!thrown) {
    ASSERT_TRUE(acks.AwaitTotal(1));
    EXPECT_TRUE(acks.failed(0));
  }
  store.Stop();
  EXPECT_TRUE(log.broken());
  EXPECT_THROW(log.Append(Rec("update", 2), acks.Make(1)), IoError);
  ::close(reader);
}

INSTANTIATE_TEST_SUITE_P(Policies, FailedSyncTest,
                         ::testing::Values(FsyncPolicy::kAlways,
                                           FsyncPolicy::kBatch),
                         [](const auto& info) {
                           return std::string(FsyncPolicyName(info.param));
                         });

// ---------------------------------------------------------- GroupCommitter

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

TEST(GroupCommitterTest, AcksInOrderWithOneSyncPerLogPerRound) {
  TempDir dir;
  std::shared_ptr<LogWriter> a =
      LogWriter::Create(dir.path() / "a.log", {}, false);
  std::shared_ptr<LogWriter> b =
      LogWriter::Create(dir.path() / "b.log", {}, false);
  GroupCommitter committer;
  Acks acks;
  // The first acknowledgement holds the commit thread until the rest is
  // queued, so that those form one round.
  std::mutex mutex;
  std::condition_variable cv;
  bool release = false;
  bool holding = false;
  AckCallback first = acks.Make(0);
  committer.Enqueue(a, [&, first](std::exception_ptr e) {
    std::unique_lock<std::mutex> lock(mutex);
    holding = true;
    cv.notify_all();
    cv.wait_for(lock, kDeadline, [&] { return release; });
    first(e);
  });
  {
    std::unique_lock<std::mutex> lock(mutex);
    ASSERT_TRUE(cv.wait_for(lock, kDeadline, [&] { return holding; }));
  }
  constexpr int kQueued = 20;
  for (int i = 1; i <= kQueued; ++i) {
    a->Append("record " + std::to_string(i));
    committer.Enqueue(i % 2 == 0 ? a : b, acks.Make(i));
  }
  {
    std::lock_guard<std::mutex> lock(mutex);
    release = true;
  }
  cv.notify_all();
  ASSERT_TRUE(acks.AwaitTotal(kQueued + 1));
  ASSERT_TRUE(Eventually([&] {
    return committer.stats().acks == static_cast<std::uint64_t>(kQueued + 1);
  }));
  std::vector<int> expected;
  for (int i = 0; i <= kQueued; ++i) expected.push_back(i);
  EXPECT_EQ(acks.order(), expected);
  const GroupCommitStats stats = committer.stats();
  EXPECT_EQ(stats.rounds, 2u);
  EXPECT_EQ(stats.syncs, 3u);  // a; then a and b once each
  for (int i = 0; i <= kQueued; ++i) {
    EXPECT_EQ(acks.count(i), 1);
    EXPECT_FALSE(acks.failed(i));
    EXPECT_NE(acks.thread(i), std::this_thread::get_id());
  }
}

TEST(GroupCommitterTest, StopCommitsWhatIsQueued) {
  TempDir dir;
  std::shared_ptr<LogWriter> a =
      LogWriter::Create(dir.path() / "a.log", {}, false);
  Acks acks;
  {
    GroupCommitter committer;
    for (int i = 0; i < 50; ++i) committer.Enqueue(a, acks.Make(i));
    committer.Stop();
    for (int i = 0; i < 50; ++i) EXPECT_EQ(acks.count(i), 1) << i;
    EXPECT_EQ(committer.stats().acks, 50u);
  }
  EXPECT_EQ(acks.order().size(), 50u);
}

TEST(GroupCommitterTest, EnqueueAfterStopSyncsInline) {
  TempDir dir;
  std::shared_ptr<LogWriter> a =
      LogWriter::Create(dir.path() / "a.log", {}, false);
  GroupCommitter committer;
  committer.Stop();
  committer.Stop();  // twice is fine
  Acks acks;
  committer.Enqueue(a, acks.Make(0));
  EXPECT_EQ(acks.count(0), 1);
  EXPECT_FALSE(acks.failed(0));
  EXPECT_EQ(acks.thread(0), std::this_thread::get_id());
}

}  // namespace
}  // namespace sigmad::server
