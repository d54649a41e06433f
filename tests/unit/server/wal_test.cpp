// The WAL: lsns in order across sessions, segment names, the roll, syncs,
// and a failed fdatasync that stops it.
#include "wal.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "sigmad/error.h"
#include "temp_dir.h"
#include "wal_record.h"

namespace sigmad::server {
namespace {

namespace fs = std::filesystem;
using test_util::TempDir;

std::vector<WalRecord> Records(const fs::path& segment) {
  std::vector<WalRecord> out;
  for (const std::string& payload :
       ReadLogFile(segment, kWalSegmentVersion).records) {
    out.push_back(*DecodeWalPayload(payload));
  }
  return out;
}

TEST(WalTest, SegmentNamesRoundTrip) {
  EXPECT_EQ(Wal::SegmentName(1), "00000000000000000001.wal");
  EXPECT_EQ(Wal::SegmentLsn(Wal::SegmentName(123456789)), 123456789u);
  EXPECT_EQ(Wal::SegmentLsn(Wal::SegmentName(UINT64_MAX)), UINT64_MAX);
  EXPECT_FALSE(Wal::SegmentLsn("1.wal"));
  EXPECT_FALSE(Wal::SegmentLsn("0000000000000000000x.wal"));
  EXPECT_FALSE(Wal::SegmentLsn("00000000000000000001.log"));
}

TEST(WalTest, RecordsOfAllSessionsGoToOneFileInLsnOrder) {
  TempDir dir;
  Wal wal(dir.path(), 1 << 20, true, 7, {}, {});
  EXPECT_EQ(wal.written(), 6u);
  EXPECT_EQ(wal.Append(1, R"({"a":1})"), 7u);
  EXPECT_EQ(wal.Append(2, R"({"b":2})"), 8u);
  EXPECT_EQ(wal.Append(1, R"({"a":3})"), 9u);
  EXPECT_EQ(wal.written(), 9u);
  const std::vector<WalRecord> records =
      Records(dir.path() / Wal::SegmentName(7));
  ASSERT_EQ(records.size(), 3u);
  EXPECT_EQ(records[1].lsn, 8u);
  EXPECT_EQ(records[1].session, 2u);
  EXPECT_EQ(records[1].json, R"({"b":2})");
  EXPECT_TRUE(wal.SyncThrough(8));
  EXPECT_FALSE(wal.SyncThrough(9));  // that one sync covered 9 too
  EXPECT_EQ(wal.stats().synced_lsn, 9u);
}

TEST(WalTest, RollsBeforeASegmentWouldPassItsSizeAndCallsBack) {
  TempDir dir;
  int rolls = 0;
  Wal wal(dir.path(), 4096, true, 1, {}, [&] { ++rolls; });
  const std::string record(1000, 'x');
  for (int i = 0; i < 10; ++i) wal.Append(i % 3, "\"" + record + "\"");
  EXPECT_GE(rolls, 2);
  const std::vector<fs::path> segments = wal.Segments();
  ASSERT_EQ(segments.size(), static_cast<std::size_t>(rolls) + 1);
  EXPECT_EQ(wal.Closed().size(), segments.size() - 1);
  std::uint64_t next = 1;
  for (const fs::path& segment : segments) {
    EXPECT_LE(fs::file_size(segment), 4096u);
    EXPECT_EQ(Wal::SegmentLsn(segment), next);
    for (const WalRecord& r : Records(segment)) EXPECT_EQ(r.lsn, next++);
  }
  EXPECT_EQ(next, 11u);
  // A rolled segment is synced: everything before the newest one is.
  EXPECT_GE(wal.stats().synced_lsn, *Wal::SegmentLsn(segments.back()) - 1);
  wal.Remove(segments.front());
  EXPECT_FALSE(fs::exists(segments.front()));
  EXPECT_EQ(wal.stats().segments, segments.size() - 1);
}

TEST(WalTest, ARecordLargerThanASegmentGetsOneOfItsOwn) {
  TempDir dir;
  Wal wal(dir.path(), 4096, false, 1, {}, {});
  wal.Append(1, "\"" + std::string(10000, 'y') + "\"");
  wal.Append(1, "2");
  EXPECT_EQ(wal.Segments().size(), 2u);
  EXPECT_EQ(Records(wal.Segments()[0]).size(), 1u);
}

TEST(WalTest, WriteAtSyncHoldsRecordsUntilTheSyncWritesThemInOne) {
  TempDir dir;
  Wal wal(dir.path(), 1 << 20, true, 1, {}, {}, /*write_at_sync=*/true);
  const fs::path segment = dir.path() / Wal::SegmentName(1);
  const std::uintmax_t empty = fs::file_size(segment);
  EXPECT_EQ(wal.Append(1, R"({"a":1})"), 1u);
  EXPECT_EQ(wal.Append(2, R"({"b":2})"), 2u);
  EXPECT_EQ(wal.written(), 2u);
  EXPECT_EQ(fs::file_size(segment), empty);  // in memory so far
  EXPECT_TRUE(wal.SyncThrough(1));
  EXPECT_EQ(wal.stats().synced_lsn, 2u);  // the round took both
  EXPECT_EQ(Records(segment).size(), 2u);
  EXPECT_EQ(wal.Append(1, R"({"a":3})"), 3u);
  // A reader of the segments sees every record appended.
  const std::vector<WalRecord> records = Records(wal.Segments().back());
  ASSERT_EQ(records.size(), 3u);
  EXPECT_EQ(records[2].json, R"({"a":3})");
  EXPECT_EQ(records[2].session, 1u);
}

TEST(WalTest, WriteAtSyncWritesTheHeldRecordsBeforeARoll) {
  TempDir dir;
  Wal wal(dir.path(), 4096, true, 1, {}, {}, /*write_at_sync=*/true);
  const std::string record(1000, 'x');
  for (int i = 0; i < 10; ++i) wal.Append(i % 3, "\"" + record + "\"");
  wal.SyncThrough(10);
  std::uint64_t next = 1;
  for (const fs::path& segment : wal.Segments()) {
    EXPECT_LE(fs::file_size(segment), 4096u);
    EXPECT_EQ(Wal::SegmentLsn(segment), next);
    for (const WalRecord& r : Records(segment)) EXPECT_EQ(r.lsn, next++);
  }
  EXPECT_EQ(next, 11u);
}

// After a failed fdatasync the kernel may have dropped the pages: the WAL
// takes nothing more. A FIFO with a reader as the segment: its writes
// succeed and its fdatasync fails (EINVAL).
TEST(WalTest, AFailedSyncBreaksIt) {
  TempDir dir;
  const fs::path fifo = dir.path() / Wal::SegmentName(1);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(reader, 0);
  Wal wal(dir.path(), 1 << 20, false, 1, {}, {});
  const std::uint64_t lsn = wal.Append(1, "{}");
  EXPECT_FALSE(wal.broken());
  EXPECT_THROW(wal.SyncThrough(lsn), IoError);
  EXPECT_TRUE(wal.broken());
  EXPECT_THROW(wal.Append(1, "{}"), IoError);
  ::close(reader);
}

// A failed sync injected (fdatasync of a FIFO fails): the WAL refuses
// records, then Reopen starts a new segment that takes them again.
TEST(WalTest, AfterAFailedSyncANewSegmentTakesRecordsAgain) {
  TempDir dir;
  const fs::path fifo = dir.path() / Wal::SegmentName(1);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(reader, 0);
  Wal wal(dir.path(), 1 << 20, false, 1, {}, {});
  const std::uint64_t lsn = wal.Append(1, "{}");
  EXPECT_THROW(wal.SyncThrough(lsn), IoError);
  EXPECT_TRUE(wal.broken());
  EXPECT_NE(wal.last_error().find("fdatasync"), std::string::npos)
      << wal.last_error();
  EXPECT_EQ(wal.stats().failures, 1u);
  EXPECT_THROW(wal.Append(1, "{}"), IoError);
  wal.Reopen();
  EXPECT_FALSE(wal.broken());
  const std::uint64_t next = wal.Append(1, "{\"a\":1}");
  EXPECT_EQ(next, lsn + 1);
  EXPECT_TRUE(wal.SyncThrough(next));
  EXPECT_EQ(wal.Segments().back(), dir.path() / Wal::SegmentName(next));
  ::close(reader);
}

// A write that fails on a full filesystem (a tmpfs the test mounts):
// the round's records are dropped and stay dropped after Reopen, and
// nothing of them is in the files.
TEST(WalTest, RecordsOfAFailedRoundAreDroppedForGood) {
  TempDir dir;
  const fs::path small = dir.path() / "small";
  fs::create_directories(small);
  if (::mount("tmpfs", small.c_str(), "tmpfs", 0, "size=64k") != 0) {
    GTEST_SKIP() << "cannot mount a tmpfs here (" << std::strerror(errno)
                 << "): needs root or CAP_SYS_ADMIN";
  }
  {
    Wal wal(small, 1 << 20, true, 1, {}, {}, /*write_at_sync=*/true);
    const std::uint64_t kept = wal.Append(1, "{\"kept\":1}");
    EXPECT_TRUE(wal.SyncThrough(kept));
    const std::string big(40 << 10, 'x');
    const std::uint64_t first = wal.Append(1, big);
    const std::uint64_t second = wal.Append(2, big);
    EXPECT_THROW(wal.SyncThrough(second), IoError);
    EXPECT_TRUE(wal.broken());
    EXPECT_TRUE(wal.Dropped(first));
    EXPECT_TRUE(wal.Dropped(second));
    EXPECT_FALSE(wal.Dropped(kept));
    EXPECT_FALSE(wal.SyncThrough(kept));  // durable before the failure
    wal.Reopen();
    EXPECT_FALSE(wal.broken());
    EXPECT_THROW(wal.SyncThrough(second), IoError);
    const std::uint64_t after = wal.Append(1, "{\"after\":1}");
    EXPECT_GT(after, second);
    EXPECT_TRUE(wal.SyncThrough(after));
    std::vector<std::uint64_t> lsns;
    for (const fs::path& segment : wal.Segments()) {
      for (const std::string& payload :
           ReadLogFile(segment, kWalSegmentVersion).records) {
        lsns.push_back(DecodeWalPayload(payload)->lsn);
      }
    }
    EXPECT_EQ(lsns, (std::vector<std::uint64_t>{kept, after}));
  }
  ::umount2(small.c_str(), MNT_DETACH);
}

}  // namespace
}  // namespace sigmad::server
