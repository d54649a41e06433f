// A session's own file, <dir>/sessions/s-<n>.snap (format version 4 of
// record_log.h, each payload lsn | record; version 2 read too). Its first
// record is the session's create, a snapshot or a tombstone ("closed",
// "quarantined"); after it come the session's later records, folded in from WAL
// segments being retired, each with the lsn it had in the WAL (a snapshot or
// tombstone carries the WAL's last lsn when it was written). The last lsn in
// the file is the WAL position it covers: a restart replays the file, then the
// session's WAL records after that position. Replace() and Fold() may run on
// different threads (the session's strand, the folding thread); a mutex orders
// them. No file descriptor is held between them (a daemon may hold many
// sessions).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "record_log.h"
#include "wal_record.h"

namespace sigmad::server {

class SessionFile {
 public:
  // `bytes`: the file's good length (nullopt when there is no file yet;
  // what follows is cut at the next fold); `covered` is its last lsn;
  // `version` its header's (an older one is rewritten at the next fold).
  // The syncs only if `sync`.
  SessionFile(std::filesystem::path path, bool sync,
              std::optional<std::uint64_t> bytes, std::uint64_t covered,
              std::uint32_t version = kSessionFileVersion);

  const std::filesystem::path& path() const { return path_; }
  std::uint64_t covered() const;
  // The file becomes this one record at `lsn`, atomically (temp file,
  // fdatasync, rename, fsync of the directory). Throws IoError.
  void Replace(std::string_view json, std::uint64_t lsn);
  // Appends the records after covered() and fdatasyncs them; without a
  // file yet it creates one holding them (temp file, fdatasync, rename) and
  // sets *created: the caller syncs the directory. Throws IoError.
  void Fold(std::span<const LsnRecord> records, bool* created);
  // The file's records as on disk now (a record being written left out).
  // Throws IoError or ParseError.
  std::vector<LsnRecord> Read() const;
  // The file was moved away: later folds start a new one.
  void Detach();

 private:
  const std::filesystem::path path_;
  const bool sync_;
  mutable std::mutex mutex_;
  std::optional<std::uint64_t> bytes_;
  std::uint64_t covered_;
  std::uint32_t version_;
};

}  // namespace sigmad::server
