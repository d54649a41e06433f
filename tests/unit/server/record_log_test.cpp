// The store's file format: CRC-32, record framing, what a damaged file
// parses to (torn tail vs corruption), and the writer.
#include "record_log.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "crc32.h"
#include "sigmad/error.h"
#include "temp_dir.h"

namespace sigmad::server {
namespace {

namespace fs = std::filesystem;

using test_util::TempDir;

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

void AppendBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::app);
  out << bytes;
}

void PutU32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>(v >> (8 * i)));
}

// The header as record_log.h documents it.
std::string Header(std::uint32_t version = kLogFormatVersion) {
  std::string out = "SIGMADLG";
  PutU32(out, version);
  PutU32(out, 0);
  return out;
}

std::string RandomBytes(std::mt19937& rng, std::size_t n) {
  std::uniform_int_distribution<int> byte(0, 255);
  std::string out(n, '\0');
  for (char& c : out) c = static_cast<char>(byte(rng));
  return out;
}

// A log of `records`, and where each record starts (ends[i] is where record
// i ends).
struct Built {
  std::string bytes;
  std::vector<std::size_t> starts;
  std::vector<std::size_t> ends;
};

Built Build(const std::vector<std::string>& records) {
  Built out;
  out.bytes = Header();
  for (const std::string& r : records) {
    out.starts.push_back(out.bytes.size());
    out.bytes += FrameRecord(r);
    out.ends.push_back(out.bytes.size());
  }
  return out;
}

const std::vector<std::string> kThree = {"first record", "the second, longer",
                                         "3rd"};

// ------------------------------------------------------------------ CRC-32

TEST(Crc32Test, CheckValue) {
  EXPECT_EQ(Crc32("123456789"), 0xCBF43926u);
  EXPECT_EQ(Crc32(""), 0u);
  EXPECT_EQ(Crc32("a"), 0xE8B7BE43u);
}

// The bit-at-a-time definition, to check the table-driven one against.
std::uint32_t BitwiseCrc32(std::string_view data) {
  std::uint32_t r = ~0u;
  for (const char c : data) {
    r ^= static_cast<unsigned char>(c);
    for (int k = 0; k < 8; ++k) r = (r & 1u) ? (r >> 1) ^ 0xEDB88320u : r >> 1;
  }
  return ~r;
}

TEST(Crc32Test, EqualsTheBitwiseDefinitionAtEveryLengthAndAlignment) {
  EXPECT_EQ(Crc32("The quick brown fox jumps over the lazy dog"), 0x414FA339u);
  std::mt19937 rng(5);
  const std::string data = RandomBytes(rng, 400);
  const std::string_view all(data);
  for (std::size_t at = 0; at < 8; ++at) {
    for (std::size_t n = 0; at + n <= 300; ++n) {
      ASSERT_EQ(Crc32(all.substr(at, n)), BitwiseCrc32(all.substr(at, n)))
          << at << " + " << n;
    }
  }
}

TEST(Crc32Test, ContinuesIncrementally) {
  const std::string text = "123456789";
  for (std::size_t cut = 0; cut <= text.size(); ++cut) {
    const std::string_view all(text);
    EXPECT_EQ(Crc32(all.substr(cut), Crc32(all.substr(0, cut))), 0xCBF43926u)
        << "cut at " << cut;
  }
  std::mt19937 rng(11);
  const std::string data = RandomBytes(rng, 5000);
  std::uint32_t crc = 0;
  std::size_t at = 0;
  std::uniform_int_distribution<std::size_t> piece(0, 300);
  while (at < data.size()) {
    const std::size_t n = std::min(piece(rng), data.size() - at);
    crc = Crc32(std::string_view(data).substr(at, n), crc);
    at += n;
  }
  EXPECT_EQ(crc, Crc32(data));
}

// ---------------------------------------------------------------- ParseLog

TEST(ParseLogTest, FrameIsLengthCrcPayload) {
  const std::string frame = FrameRecord("abc");
  ASSERT_EQ(frame.size(), kRecordHeaderBytes + 3);
  std::string expected;
  PutU32(expected, 3);
  PutU32(expected, Crc32("abc"));
  expected += "abc";
  EXPECT_EQ(frame, expected);
}

TEST(ParseLogTest, EmptyLogHasNoRecords) {
  const LogContents log = ParseLog(Header(), "empty");
  EXPECT_TRUE(log.records.empty());
  EXPECT_EQ(log.valid_bytes, kLogHeaderBytes);
  EXPECT_EQ(log.file_bytes, kLogHeaderBytes);
  EXPECT_FALSE(log.torn_tail);
  EXPECT_FALSE(log.corruption);
}

TEST(ParseLogTest, RoundTripsManyRecordsOfRandomSizes) {
  std::mt19937 rng(2024);
  std::uniform_int_distribution<std::size_t> size(1, 3000);
  std::vector<std::string> records;
  for (int i = 0; i < 300; ++i) records.push_back(RandomBytes(rng, size(rng)));
  records.push_back(std::string(1, '\0'));    // a single zero byte
  records.push_back(std::string(100, '\0'));  // all zeros
  const Built built = Build(records);
  const LogContents log = ParseLog(built.bytes, "random");
  EXPECT_EQ(log.records, records);
  EXPECT_EQ(log.valid_bytes, built.bytes.size());
  EXPECT_EQ(log.file_bytes, built.bytes.size());
  EXPECT_FALSE(log.torn_tail);
  EXPECT_FALSE(log.corruption) << *log.corruption;
}

// A crash can cut the file anywhere: the whole records before the cut come
// back, nothing else, and it is never mistaken for damage.
TEST(ParseLogTest, EveryTruncationGivesTheWholeRecordsBeforeIt) {
  const Built built = Build(kThree);
  for (std::size_t cut = 0; cut <= built.bytes.size(); ++cut) {
    const std::string_view bytes = std::string_view(built.bytes).substr(0, cut);
    if (cut < kLogHeaderBytes) {
      EXPECT_THROW(ParseLog(bytes, "cut"), ParseError) << "cut at " << cut;
      continue;
    }
    std::size_t whole = 0;
    while (whole < built.ends.size() && built.ends[whole] <= cut) ++whole;
    const std::size_t boundary =
        whole == 0 ? kLogHeaderBytes : built.ends[whole - 1];
    const LogContents log = ParseLog(bytes, "cut");
    EXPECT_FALSE(log.corruption) << "cut at " << cut << ": " << *log.corruption;
    EXPECT_EQ(log.records,
              std::vector<std::string>(kThree.begin(), kThree.begin() + whole))
        << "cut at " << cut;
    EXPECT_EQ(log.valid_bytes, boundary) << "cut at " << cut;
    EXPECT_EQ(log.file_bytes, cut);
    EXPECT_EQ(log.torn_tail, cut != boundary) << "cut at " << cut;
  }
}

TEST(ParseLogTest, DamageInTheLastRecordIsATornTail) {
  const Built built = Build(kThree);
  // Every byte of the last record's crc and payload.
  for (std::size_t at = built.starts[2] + 4; at < built.ends[2]; ++at) {
    std::string bytes = built.bytes;
    bytes[at] ^= 0x5A;
    const LogContents log = ParseLog(bytes, "flipped");
    EXPECT_TRUE(log.torn_tail) << "byte " << at;
    EXPECT_FALSE(log.corruption) << "byte " << at;
    EXPECT_EQ(log.records,
              std::vector<std::string>(kThree.begin(), kThree.begin() + 2));
    EXPECT_EQ(log.valid_bytes, built.starts[2]);
  }
}

TEST(ParseLogTest, DamageInAMiddleRecordIsCorruption) {
  const Built built = Build(kThree);
  // Every byte of the second record: header and payload.
  for (std::size_t at = built.starts[1]; at < built.ends[1]; ++at) {
    std::string bytes = built.bytes;
    bytes[at] ^= 0x5A;
    const LogContents log = ParseLog(bytes, "flipped");
    ASSERT_TRUE(log.corruption) << "byte " << at;
    EXPECT_FALSE(log.torn_tail) << "byte " << at;
    EXPECT_NE(log.corruption->find("offset " + std::to_string(built.starts[1])),
              std::string::npos)
        << *log.corruption;
    EXPECT_EQ(log.records, std::vector<std::string>{kThree[0]});
    EXPECT_EQ(log.valid_bytes, built.starts[1]);
  }
}

TEST(ParseLogTest, ALengthRunningPastTheEndWithGoodRecordsAfterIsCorruption) {
  const Built built = Build(kThree);
  std::string bytes = built.bytes;
  bytes[built.starts[1] + 2] = 0x01;  // length + 65536: past the end
  const LogContents log = ParseLog(bytes, "long");
  ASSERT_TRUE(log.corruption);
  EXPECT_EQ(log.records, std::vector<std::string>{kThree[0]});
}

TEST(ParseLogTest, TrailingZerosAreATornTail) {
  const Built built = Build(kThree);
  for (std::size_t zeros : {1, 3, 8, 9, 100, 5000}) {
    const LogContents log =
        ParseLog(built.bytes + std::string(zeros, '\0'), "zeros");
    EXPECT_TRUE(log.torn_tail) << zeros << " zeros";
    EXPECT_FALSE(log.corruption) << zeros << " zeros";
    EXPECT_EQ(log.records, kThree);
    EXPECT_EQ(log.valid_bytes, built.bytes.size());
    EXPECT_EQ(log.file_bytes, built.bytes.size() + zeros);
  }
}

TEST(ParseLogTest, AHalfWrittenRecordAfterTheLastIsATornTail) {
  const Built built = Build(kThree);
  const std::string next = FrameRecord("a record that was being written");
  for (std::size_t n = 1; n < next.size(); ++n) {
    const LogContents log = ParseLog(built.bytes + next.substr(0, n), "half");
    EXPECT_TRUE(log.torn_tail) << n;
    EXPECT_FALSE(log.corruption) << n;
    EXPECT_EQ(log.records, kThree);
  }
}

TEST(ParseLogTest, BadHeaderIsAParseError) {
  const Built built = Build(kThree);
  std::string magic = built.bytes;
  magic[0] = 'X';
  EXPECT_THROW(ParseLog(magic, "magic"), ParseError);
  std::string version =
      Header(kLogFormatVersion + 1) + built.bytes.substr(kLogHeaderBytes);
  EXPECT_THROW(ParseLog(version, "version"), ParseError);
  EXPECT_THROW(ParseLog(Header(0), "version"), ParseError);
  EXPECT_THROW(ParseLog("", "empty"), ParseError);
  EXPECT_THROW(ParseLog("SIGMADLG", "short"), ParseError);
  try {
    ParseLog(version, "some.log");
    FAIL() << "no ParseError";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("some.log"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("version 2"), std::string::npos)
        << e.what();
  }
}

TEST(ParseLogTest, EachVersionIsReadAsItselfOnly) {
  std::string v4 = Header(kSessionFileVersion);
  v4 += FrameRecord("payload");
  EXPECT_EQ(ParseLog(v4, "v4", kSessionFileVersion).records,
            std::vector<std::string>{"payload"});
  EXPECT_EQ(ParseLog(v4, "v4", kSessionFileVersion).version, 4u);
  EXPECT_THROW(ParseLog(v4, "v4"), ParseError);
  EXPECT_THROW(ParseLog(v4, "v4", kWalSegmentVersion), ParseError);
}

// A session file or WAL segment of the JSON-only version before is read
// by the reader of the current one, and nothing else crosses over.
TEST(ParseLogTest, TheCurrentVersionsAlsoReadTheOnesBefore) {
  for (const auto& [current, before] :
       {std::pair{kSessionFileVersion, kJsonSessionFileVersion},
        std::pair{kWalSegmentVersion, kJsonWalSegmentVersion}}) {
    std::string old = Header(before);
    old += FrameRecord("{}");
    const LogContents read = ParseLog(old, "old", current);
    EXPECT_EQ(read.records, std::vector<std::string>{"{}"});
    EXPECT_EQ(read.version, before);
    EXPECT_THROW(ParseLog(old, "old", kLogFormatVersion), ParseError);
  }
  EXPECT_THROW(
      ParseLog(Header(kJsonSessionFileVersion), "x", kWalSegmentVersion),
      ParseError);
  EXPECT_THROW(
      ParseLog(Header(kJsonWalSegmentVersion), "x", kSessionFileVersion),
      ParseError);
}

TEST(LogWriterTest, SetVersionRewritesTheHeaderAndKeepsTheRecords) {
  TempDir dir;
  const fs::path path = dir.path() / "s.snap";
  LogWriter::Create(path, kThree, true, kJsonSessionFileVersion);
  {
    std::shared_ptr<LogWriter> writer = LogWriter::Open(
        path, ReadLogFile(path, kSessionFileVersion).valid_bytes);
    writer->SetVersion(kSessionFileVersion);
    writer->Append("fourth");
    writer->Sync();
  }
  const LogContents read = ReadLogFile(path, kSessionFileVersion);
  EXPECT_EQ(read.version, kSessionFileVersion);
  std::vector<std::string> expected = kThree;
  expected.push_back("fourth");
  EXPECT_EQ(read.records, expected);
  EXPECT_FALSE(read.torn_tail);
}

TEST(ParseLogTest, NextGoodRecordFindsWhereReadingCanGoOn) {
  const Built built = Build(kThree);
  std::string bytes = built.bytes;
  bytes[built.starts[1] + kRecordHeaderBytes] ^= 0x20;
  const LogContents damaged = ParseLog(bytes, "damaged");
  ASSERT_TRUE(damaged.corruption);
  EXPECT_EQ(damaged.corruption_offset, built.starts[1]);
  EXPECT_EQ(NextGoodRecord(bytes, damaged.valid_bytes), built.starts[2]);
  const LogContents rest = ParseRecords(bytes, built.starts[2]);
  EXPECT_EQ(rest.records, std::vector<std::string>{"3rd"});
  EXPECT_FALSE(NextGoodRecord(bytes, built.starts[2]));
}

// --------------------------------------------------------------- LogWriter

TEST(LogWriterTest, CreateWritesTheHeaderAndRecords) {
  TempDir dir;
  const fs::path path = dir.path() / "a.log";
  std::shared_ptr<LogWriter> writer =
      LogWriter::Create(path, std::vector<std::string>(kThree), true);
  EXPECT_EQ(ReadBytes(path), Build(kThree).bytes);
  EXPECT_EQ(writer->bytes(), fs::file_size(path));
  EXPECT_EQ(writer->path(), path);
  writer->Sync();
}

TEST(LogWriterTest, CreateReplacesAnExistingFile) {
  TempDir dir;
  const fs::path path = dir.path() / "a.log";
  WriteBytes(path, std::string(1000, 'x'));
  LogWriter::Create(path, {}, false);
  EXPECT_EQ(ReadBytes(path), Header());
}

TEST(LogWriterTest, AppendsAreReadBack) {
  TempDir dir;
  const fs::path path = dir.path() / "a.log";
  std::shared_ptr<LogWriter> writer =
      LogWriter::Create(path, std::vector<std::string>{kThree[0]}, false);
  writer->Append(kThree[1]);
  writer->Append(kThree[2]);
  writer->Sync();
  EXPECT_EQ(writer->bytes(), fs::file_size(path));
  const LogContents log = ReadLogFile(path);
  EXPECT_EQ(log.records, kThree);
  EXPECT_FALSE(log.torn_tail);
  EXPECT_THROW(writer->Append(""), IoError);
  EXPECT_EQ(ReadLogFile(path).records, kThree);
}

TEST(LogWriterTest, OpenCutsTheTornTailAndAppendsAfterIt) {
  TempDir dir;
  const fs::path path = dir.path() / "a.log";
  LogWriter::Create(path, std::vector<std::string>(kThree), false);
  const std::uint64_t good = fs::file_size(path);
  AppendBytes(path, FrameRecord("never finished").substr(0, 11));
  LogContents log = ReadLogFile(path);
  ASSERT_TRUE(log.torn_tail);
  ASSERT_EQ(log.valid_bytes, good);

  std::shared_ptr<LogWriter> writer = LogWriter::Open(path, log.valid_bytes);
  EXPECT_EQ(fs::file_size(path), good);
  EXPECT_EQ(writer->bytes(), good);
  writer->Append("fourth");
  writer.reset();
  log = ReadLogFile(path);
  EXPECT_FALSE(log.torn_tail);
  EXPECT_FALSE(log.corruption);
  std::vector<std::string> expected = kThree;
  expected.push_back("fourth");
  EXPECT_EQ(log.records, expected);
  EXPECT_EQ(log.valid_bytes, fs::file_size(path));
}

TEST(LogWriterTest, OpenOfAMissingFileThrows) {
  TempDir dir;
  EXPECT_THROW(LogWriter::Open(dir.path() / "none.log", kLogHeaderBytes),
               IoError);
  EXPECT_THROW(ReadLogFile(dir.path() / "none.log"), IoError);
  EXPECT_THROW(LogWriter::Create(dir.path() / "no" / "dir.log", {}, false),
               IoError);
}

TEST(LogWriterTest, ReplaceLogFileLeavesOnlyTheNewRecords) {
  TempDir dir;
  const fs::path path = dir.path() / "a.log";
  LogWriter::Create(path, std::vector<std::string>(kThree), true);
  // A leftover of an earlier, interrupted replace is overwritten.
  WriteBytes(fs::path(path.string() + ".tmp"), "stale");
  const std::vector<std::string> fresh = {"snapshot", "and one more"};
  std::shared_ptr<LogWriter> writer = ReplaceLogFile(path, fresh, true);
  EXPECT_FALSE(fs::exists(path.string() + ".tmp"));
  EXPECT_EQ(writer->path(), path);
  EXPECT_EQ(ReadLogFile(path).records, fresh);
  // The writer appends to the new file.
  writer->Append("after");
  EXPECT_EQ(writer->bytes(), fs::file_size(path));
  std::vector<std::string> expected = fresh;
  expected.push_back("after");
  EXPECT_EQ(ReadLogFile(path).records, expected);
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    files.push_back(entry.path());
  }
  EXPECT_EQ(files, std::vector<fs::path>{path});
}

// Once a bug, kept as a regression test: ReplaceLogFile of a path without a
// directory part ("a.log", in the working directory) renames the file into
// place, then fsyncs path.parent_path(), which is "", and throws IoError
// ("cannot open directory : No such file or directory") although the replace
// succeeded.
TEST(LogWriterTest, ReplaceLogFileOfARelativePathInTheWorkingDirectory) {
  TempDir dir;
  // In the test's directory until the end of the test.
  struct WorkingDirectory {
    explicit WorkingDirectory(const fs::path& dir) : saved(fs::current_path()) {
      fs::current_path(dir);
    }
    ~WorkingDirectory() { fs::current_path(saved); }
    fs::path saved;
  } in_dir(dir.path());
  LogWriter::Create("a.log", std::vector<std::string>(kThree), true);
  const std::vector<std::string> fresh = {"snapshot"};
  EXPECT_NO_THROW(ReplaceLogFile("a.log", fresh, true));
  EXPECT_EQ(ReadLogFile(dir.path() / "a.log").records, fresh);
}

TEST(LogWriterTest, SyncDirectory) {
  TempDir dir;
  SyncDirectory(dir.path());
  EXPECT_THROW(SyncDirectory(dir.path() / "missing"), IoError);
}

}  // namespace
}  // namespace sigmad::server
