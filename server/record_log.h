// The store's file format: an append-only log of opaque records, each framed
// with its length and a CRC-32, after a header naming the format version.
//
//   header  "SIGMADLG" | version u32 | reserved u32           (16 bytes)
//   record  length u32 | crc32(payload) u32 | payload bytes   (8 + length)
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

namespace sigmad::server {

inline constexpr std::uint32_t kLogFormatVersion = 1;
inline constexpr std::size_t kLogHeaderBytes = 16;
inline constexpr std::size_t kRecordHeaderBytes = 8;
// A record longer than this is damage, not data.
inline constexpr std::uint32_t kMaxRecordBytes = 1u << 30;

// When an acknowledged record must be on stable storage.
enum class FsyncPolicy {
  kAlways,  // fdatasync before each acknowledgement
  kBatch,   // group commit: one fdatasync per log per round, then the acks
  kNone,    // written to the OS only (survives a crash of the daemon, not
            // of the machine)
};
const char* FsyncPolicyName(FsyncPolicy policy);
std::optional<FsyncPolicy> ParseFsyncPolicy(std::string_view name);

struct LogContents {
  std::vector<std::string> records;  // the good prefix
  std::uint64_t valid_bytes = 0;     // header + the good records
  std::uint64_t file_bytes = 0;
  bool torn_tail = false;  // bytes after valid_bytes were dropped
  // Set for mid-file damage: where and what ("offset 4096: checksum
  // mismatch"); records then holds what came before it.
  std::optional<std::string> corruption;
};

// Reads a whole log. Throws IoError when the file cannot be read and
// ParseError when it is not a log of this version (bad header).
LogContents ReadLogFile(const std::filesystem::path& path);

// Parses the bytes of a log file (exposed for tests).
LogContents ParseLog(std::string_view bytes, const std::string& source);

// length | crc | payload.
std::string FrameRecord(std::string_view payload);

// An open log, appended to by one thread at a time; Sync() may run on
// another thread concurrently with Append().
class LogWriter {
 public:
  // Creates `path` (replacing any file there) with the header and
  // `records`; fdatasyncs it if `sync`. Throws IoError.
  static std::shared_ptr<LogWriter> Create(const std::filesystem::path& path,
                                           std::span<const std::string> records,
                                           bool sync);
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
  // fdatasync. Throws IoError.
  void Sync();
  std::uint64_t bytes() const { return bytes_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  friend std::shared_ptr<LogWriter> ReplaceLogFile(
      const std::filesystem::path& path, std::span<const std::string> records,
      bool sync);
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
// only if `sync`). Returns a writer appending to the new file.
std::shared_ptr<LogWriter> ReplaceLogFile(const std::filesystem::path& path,
                                          std::span<const std::string> records,
                                          bool sync);

}  // namespace sigmad::server
