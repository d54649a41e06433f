// The daemon's one write-ahead log of session records (DESIGN.md §7):
// segments <dir>/wal/<first lsn, 20 digits>.wal in format version 3 of
// record_log.h, each record naming its lsn and its session. Appends from
// every session's strand go to the newest segment under one mutex, in lsn
// order; one fdatasync makes everything written so far durable, whatever
// the session. A segment is rolled once the next record would take it past
// segment_bytes: it is fdatasynced (unless nothing is ever synced), a new
// one is created and the directory synced, so only the newest segment can
// end in a torn write. Closed segments wait for the store to fold their
// records into the session files (segment folding, store.h) and remove them.
//
// With `write_at_sync` (the batch policy, whose acknowledgements wait for
// the sync anyway) Append only frames the record into memory, and
// SyncThrough writes everything appended so far with one write() before
// its fdatasync: one system call per group-commit round instead of one per
// record. A kill -9 then loses the records of the round in progress, which
// no one was told were stored.
//
// A failed write or sync breaks the WAL (Break): what was never
// acknowledged is dropped at once (the newest segment is cut back to what
// is acknowledged, the records framed in memory are discarded, their lsns
// remembered as dropped), so the files hold exactly what was acknowledged
// while appends are refused. Reopen() then starts a new segment: once its
// header is written and synced the WAL takes records again, and the lsns
// go on after the dropped ones (a gap recovery reads past).
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "record_log.h"
#include "sigmad/error.h"

namespace sigmad::server {

struct WalStats {
  std::uint64_t segments = 0;  // live segments, the newest one included
  std::uint64_t bytes = 0;     // their bytes
  // fdatasyncs of segments, and fsyncs of the directory for a new one
  std::uint64_t syncs = 0;
  std::uint64_t written_lsn = 0;
  std::uint64_t synced_lsn = 0;
  std::uint64_t failures = 0;    // times a write or sync broke it
  std::uint64_t recoveries = 0;  // times Reopen made it take records again
  bool broken = false;  // refusing appends (read with the counts above)
};

class Wal {
 public:
  // The segment file name of a segment whose first record is `lsn`, and
  // back (nullopt for a name that is not a segment's).
  static std::string SegmentName(std::uint64_t first_lsn);
  static std::optional<std::uint64_t> SegmentLsn(
      const std::filesystem::path& file);

  // Creates a new segment in `dir` (which exists) for records from
  // `next_lsn` on; `closed` are the older segments still in the directory,
  // oldest first. `on_roll` (may be empty) runs after each roll, outside
  // the lock. Throws IoError.
  Wal(std::filesystem::path dir, std::uint64_t segment_bytes, bool sync,
      std::uint64_t next_lsn, std::vector<std::filesystem::path> closed,
      std::function<void()> on_roll, bool write_at_sync = false,
      bool acked_when_written = false);
  Wal(const Wal&) = delete;
  Wal& operator=(const Wal&) = delete;

  // `acked_when_written`: a record is acknowledged once written to the OS
  // (the interval and none policies), so a failure keeps what was written;
  // otherwise only what was synced counts as acknowledged.
  //
  // Writes one record of session `session` to the OS (or, write_at_sync,
  // to memory) and returns its lsn. Throws IoError; the WAL is then broken
  // (takes no more records until Reopen).
  std::uint64_t Append(std::uint64_t session, std::string_view json);
  // Makes every record through `lsn` durable; returns whether it had to
  // call fdatasync. Throws IoError; the WAL is then broken (after a failed
  // fdatasync the kernel may have dropped the pages: later syncs prove
  // nothing). Throws IoError too for an lsn that a failure dropped.
  bool SyncThrough(std::uint64_t lsn);
  // After a failure: a new segment (the old one, cut back to what was
  // acknowledged, is closed, or removed if it holds no record), written
  // and synced; the WAL then takes records again. Does nothing unless
  // broken. Throws IoError (still broken).
  void Reopen();
  // Whether a failure dropped the record `lsn` (never acknowledged).
  bool Dropped(std::uint64_t lsn) const;
  // What broke the WAL last ("" before any failure).
  std::string last_error() const;
  // The lsn of the last record appended (0 before the first ever).
  std::uint64_t written() const;
  bool broken() const { return broken_.load(); }
  // Closed segments not removed yet, oldest first.
  std::vector<std::filesystem::path> Closed() const;
  // Every live segment, the newest last, with every record appended so far
  // written to it (for a reader of their files). Throws IoError.
  std::vector<std::filesystem::path> Segments();
  // Deletes a closed segment. Throws IoError.
  void Remove(const std::filesystem::path& segment);
  WalStats stats() const;

 private:
  // With mutex_ held.
  void Roll();
  // In a catch block: breaks the WAL with the exception in flight and
  // drops what was not acknowledged. `locked`: mutex_ is held.
  void Break(bool locked);
  void DropUnacknowledged();
  // The error an append gets while the WAL is broken.
  IoError Refusal() const;
  // A new segment from `first_lsn` on, its header (and the directory)
  // synced if sync_. Throws IoError.
  std::shared_ptr<LogWriter> NewSegment(std::uint64_t first_lsn);
  // Writes what write_at_sync holds in memory to the newest segment; a
  // failure breaks the WAL and throws IoError.
  void WritePending();
  void Open(std::uint64_t first_lsn);

  const std::filesystem::path dir_;
  const std::uint64_t segment_bytes_;
  const bool sync_;
  const std::function<void()> on_roll_;
  const bool write_at_sync_;
  const bool acked_when_written_;
  mutable std::mutex mutex_;
  std::shared_ptr<LogWriter> current_;
  std::uint64_t current_records_ = 0;
  std::string pending_;  // framed records not written yet (write_at_sync)
  std::uint64_t pending_records_ = 0;
  std::vector<std::filesystem::path> closed_;
  std::uint64_t closed_bytes_ = 0;
  std::uint64_t next_lsn_;
  std::uint64_t synced_lsn_;
  std::uint64_t synced_bytes_ = 0;  // of current_, durable
  std::uint64_t syncs_ = 0;
  std::uint64_t failures_ = 0;
  std::uint64_t recoveries_ = 0;
  // Inclusive lsn ranges a failure dropped.
  std::vector<std::pair<std::uint64_t, std::uint64_t>> dropped_;
  std::string last_error_;
  std::atomic<bool> broken_{false};
};

}  // namespace sigmad::server
