// The store's file format: an append-only log of opaque records, each framed
// with its length and a CRC-32, after a header naming the format version.
//
//   header  "SIGMADLG" | version u32 | reserved u32           (16 bytes)
//   record  length u32 | crc32(payload) u32 | payload bytes   (8 + length)
//
// The version says what a payload holds (the framing is the same):
//   1  one JSON document: a job's log, and a session's log before the WAL
//   2  lsn u64 | JSON: a session file (session_file.h), read only
//   3  lsn u64 | session u64 | JSON: a segment of the WAL (wal.h), read only
//   4  lsn u64 | record: a session file
//   5  lsn u64 | session u64 | record: a segment of the WAL
// where a record is JSON text or a compact session.update
// (stored_record.h, compact_update.h). Versions 4 and 5 are written; a
// reader of one also reads the version before it (2, 3), whose records are
// all JSON text: a data directory of the daemon before the compact
// records is read as it is, and a version 2 session file becomes version 4
// when records are next folded into it (its header rewritten).
//
// Integers are little-endian. A crash can cut the last writes short or leave
// only some of their pages (zeros or old bytes in between), so a bad record
// after which no good record follows is a torn tail: the records before it
// are good, the rest is dropped. A good record after a bad one is damage the
// crash model does not explain: corruption.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "fsync_policy.h"

namespace sigmad::server {

inline constexpr std::uint32_t kLogFormatVersion = 1;
inline constexpr std::uint32_t kSessionFileVersion = 4;
inline constexpr std::uint32_t kWalSegmentVersion = 5;
inline constexpr std::uint32_t kJsonSessionFileVersion = 2;
inline constexpr std::uint32_t kJsonWalSegmentVersion = 3;

// The older version a reader of `version` also accepts (0: none).
constexpr std::uint32_t AlsoReads(std::uint32_t version) {
  return version == kSessionFileVersion  ? kJsonSessionFileVersion
         : version == kWalSegmentVersion ? kJsonWalSegmentVersion
                                         : 0;
}
inline constexpr std::size_t kLogHeaderBytes = 16;
inline constexpr std::size_t kRecordHeaderBytes = 8;
// A record longer than this is damage, not data.
inline constexpr std::uint32_t kMaxRecordBytes = 1u << 30;

// `Record`: std::string (copies), or std::string_view (views into the
// bytes parsed, which the caller keeps).
template <typename Record>
struct BasicLogContents {
  std::vector<Record> records;    // the good prefix
  std::uint64_t valid_bytes = 0;  // header + the good records
  std::uint64_t file_bytes = 0;
  bool torn_tail = false;  // bytes after valid_bytes were dropped
  // Set for mid-file damage: where and what ("offset 4096: checksum
  // mismatch"); records then holds what came before it.
  std::optional<std::string> corruption;
  std::uint64_t corruption_offset = 0;  // where, when corruption is set
  std::uint32_t version = 0;            // the header's (ParseLog)
};
using LogContents = BasicLogContents<std::string>;
using LogView = BasicLogContents<std::string_view>;

// Reads a whole log. Throws IoError when the file cannot be read and
// ParseError when it is not a log of `version` or AlsoReads(version) (bad
// header).
LogContents ReadLogFile(const std::filesystem::path& path,
                        std::uint32_t version = kLogFormatVersion);

// Parses the bytes of a log file (exposed for tests).
LogContents ParseLog(std::string_view bytes, const std::string& source,
                     std::uint32_t version = kLogFormatVersion);
// ParseLog without copying the records: views into `bytes`.
LogView ViewLog(std::string_view bytes, const std::string& source,
                std::uint32_t version);
// Parses the records from offset `at` on (no header there); valid_bytes is
// where the good ones end.
LogContents ParseRecords(std::string_view bytes, std::size_t at);
// The offset of the first good record after `at` (within the scan bound).
std::optional<std::size_t> NextGoodRecord(std::string_view bytes,
                                          std::size_t at);
// The bytes of a file. Throws IoError.
std::string ReadFileBytes(const std::filesystem::path& path);

// length | crc | payload.
std::string FrameRecord(std::string_view payload);

// An open log, appended to by one thread at a time; Sync() may run on
// another thread concurrently with Append().
class LogWriter {
 public:
  // Creates `path` (replacing any file there) with the header and
  // `records`; fdatasyncs it if `sync`. Throws IoError.
  static std::shared_ptr<LogWriter> Create(
      const std::filesystem::path& path, std::span<const std::string> records,
      bool sync, std::uint32_t version = kLogFormatVersion);
  // Opens an existing log to append after its first `valid_bytes` (what
  // follows, a torn tail, is cut off). Throws IoError.
  static std::shared_ptr<LogWriter> Open(const std::filesystem::path& path,
                                         std::uint64_t valid_bytes);
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  // Appends one record with a single write (retried on short writes). On
  // failure the file is cut back to its previous end and IoError thrown.
  void Append(std::string_view payload);
  // Appends records framed already (FrameRecord's, back to back) with a
  // single write, as Append does one.
  void AppendFrames(std::string_view frames);
  // fdatasync. Throws IoError.
  void Sync();
  // Cuts the log back to its first `bytes` (a record boundary), for the
  // next append to follow. Throws IoError.
  void Truncate(std::uint64_t bytes);
  // Rewrites the header's version in place (synced by the next Sync()).
  // Throws IoError.
  void SetVersion(std::uint32_t version);
  std::uint64_t bytes() const { return bytes_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  friend std::shared_ptr<LogWriter> ReplaceLogFile(
      const std::filesystem::path& path, std::span<const std::string> records,
      bool sync, std::uint32_t version, bool sync_directory);
  LogWriter(std::filesystem::path path, int fd, std::uint64_t bytes)
      : path_(std::move(path)), fd_(fd), bytes_(bytes) {}

  std::filesystem::path path_;
  int fd_ = -1;
  std::uint64_t bytes_ = 0;
};

// fsync of a directory, so that a rename or create in it is durable.
// Throws IoError.
void SyncDirectory(const std::filesystem::path& dir);

// Atomically replaces `path` with a log of `records`: writes path + ".tmp",
// fdatasyncs it, renames it over `path`, fsyncs the directory (the syncs
// only if `sync`; the directory's only if `sync_directory` too, for a
// caller that syncs it once after many). Returns a writer appending to the
// new file.
std::shared_ptr<LogWriter> ReplaceLogFile(
    const std::filesystem::path& path, std::span<const std::string> records,
    bool sync, std::uint32_t version = kLogFormatVersion,
    bool sync_directory = true);

}  // namespace sigmad::server
