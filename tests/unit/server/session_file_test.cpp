// A session's file: a snapshot replaces it, folds append what it does not
// cover yet, and it is read back with its lsns.
#include "session_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "temp_dir.h"

namespace sigmad::server {
namespace {

namespace fs = std::filesystem;
using test_util::TempDir;

std::vector<std::uint64_t> Lsns(const std::vector<LsnRecord>& records) {
  std::vector<std::uint64_t> out;
  for (const LsnRecord& r : records) out.push_back(r.lsn);
  return out;
}

TEST(SessionFileTest, FoldCreatesTheFileThenAppendsWhatItDoesNotCover) {
  TempDir dir;
  SessionFile file(dir.path() / "s-1.snap", true, std::nullopt, 0);
  EXPECT_TRUE(file.Read().empty());
  bool created = false;
  const std::vector<LsnRecord> first = {{3, "create"}, {5, "update 5"}};
  file.Fold(first, &created);
  EXPECT_TRUE(created);
  EXPECT_EQ(file.covered(), 5u);
  created = false;
  // A fold that overlaps what the file holds (a retry) adds the rest only.
  const std::vector<LsnRecord> second = {{5, "update 5"}, {9, "update 9"}};
  file.Fold(second, &created);
  EXPECT_FALSE(created);
  const std::vector<LsnRecord> read = file.Read();
  EXPECT_EQ(Lsns(read), (std::vector<std::uint64_t>{3, 5, 9}));
  EXPECT_EQ(read[2].json, "update 9");
  EXPECT_EQ(ReadLogFile(file.path(), kSessionFileVersion).records.size(), 3u);
}

TEST(SessionFileTest, ASnapshotReplacesItAndLaterFoldsSkipWhatItCovers) {
  TempDir dir;
  SessionFile file(dir.path() / "s-2.snap", true, std::nullopt, 0);
  bool created = false;
  const std::vector<LsnRecord> records = {{1, "create"}, {2, "u2"}};
  file.Fold(records, &created);
  file.Replace("snapshot", 10);
  EXPECT_EQ(file.covered(), 10u);
  const std::vector<LsnRecord> late = {{4, "u4"}, {10, "u10"}, {12, "u12"}};
  file.Fold(late, &created);
  const std::vector<LsnRecord> read = file.Read();
  EXPECT_EQ(Lsns(read), (std::vector<std::uint64_t>{10, 12}));
  EXPECT_EQ(read[0].json, "snapshot");
  EXPECT_FALSE(fs::exists(dir.path() / "s-2.snap.tmp"));
}

TEST(SessionFileTest, DetachedFileStartsAnew) {
  TempDir dir;
  SessionFile file(dir.path() / "s-3.snap", false, std::nullopt, 0);
  file.Replace("tombstone", 4);
  fs::rename(file.path(), dir.path() / "aside");
  file.Detach();
  EXPECT_TRUE(file.Read().empty());
  bool created = false;
  const std::vector<LsnRecord> records = {{5, "x"}};
  file.Fold(records, &created);
  EXPECT_TRUE(created);
  EXPECT_EQ(Lsns(file.Read()), (std::vector<std::uint64_t>{5}));
}

}  // namespace
}  // namespace sigmad::server
