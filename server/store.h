// Durability (DESIGN.md §7): under the data directory,
//
//   <dir>/wal/<lsn>.wal        every session's records, one shared log
//                              (wal.h), segmented
//   <dir>/sessions/s-<n>.snap  a session's file: its create, snapshot or
//                              tombstone, and the records folded into it
//                              from retired segments (session_file.h)
//   <dir>/jobs/j-<n>.log       spec, then checkpoint ..., result
//   <dir>/quarantine/          what was found damaged, moved aside
//
// A session request is acknowledged only after its record is in the WAL
// under the fsync policy: one fdatasync of the WAL makes every session's
// records durable at once. When a segment is rolled, the folding thread
// appends each session's records of it to the session's file (skipping what
// a snapshot there already covers), fdatasyncs those files and deletes the
// segment. A snapshot (Rewrite) replaces the session file atomically by one
// record covering the WAL up to then. On start Recover() reads the session
// files, then the WAL, and hands each session its records in order: the
// file's, then its WAL records after the file's last lsn. A session log of
// the format before the WAL (<dir>/sessions/s-<n>.log) is turned into a
// session file first. What recovery does with damage is in Recover().
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "background_loop.h"
#include "durable_log.h"
#include "fsync_policy.h"
#include "group_commit.h"
#include "session_file.h"
#include "sigmad/util/thread_pool.h"
#include "wal.h"

namespace sigmad::server {

struct StoreOptions {
  // Empty: nothing is stored (sessions and jobs live in memory).
  std::string dir;
  FsyncPolicy fsync = FsyncPolicy::kBatch;
  // kInterval: the WAL is fdatasynced at most this often.
  int fsync_interval_ms = 1000;
  // A WAL segment is rolled before a record would take it past this.
  std::uint64_t segment_bytes = std::uint64_t{64} << 20;
  // A session is compacted to a snapshot once this many records follow
  // its first one.
  std::size_t compact_records = 10000;
  // After a failed write or sync, how often a new WAL segment is tried.
  int reopen_interval_ms = 1000;

  std::string Validate() const;
};

enum class LogKind { kSession, kJob };

struct RecoveredLog {
  std::string name;  // "j-2"
  std::vector<nlohmann::json> records;
  std::shared_ptr<DurableLog> log;  // appends continue here
};

// A session's records as stored (stored_record.h), viewing the bytes read
// (StoreRecovery::buffers): decoded one at a time as they are replayed, so
// that the store's records are neither copied nor all JSON documents at
// once. The first one is a create or a snapshot.
struct RecoveredSession {
  std::string name;  // "s-3"
  std::vector<std::string_view> records;
  std::shared_ptr<DurableLog> log;  // appends continue here
};

struct StoreRecovery {
  std::vector<RecoveredSession> sessions;  // by number; closed ones left out
  std::vector<RecoveredLog> jobs;
  std::uint64_t next_session = 1;  // above every number ever used here
  std::uint64_t next_job = 1;
  std::vector<std::string> torn;         // names whose torn tail was cut
  std::vector<std::string> quarantined;  // "name: reason"
  std::size_t migrated = 0;  // session logs of the format before the WAL
  // The files' bytes that the sessions' records view.
  std::vector<std::shared_ptr<const std::string>> buffers;
};

struct StoreStats {
  // Whether the WAL takes records ("ok") or refuses them after a failed
  // write or sync ("refusing writes", retried every second), and what
  // failed last.
  bool refusing_writes = false;
  std::string last_error;
  std::uint64_t write_failures = 0;  // times the WAL broke
  std::uint64_t recoveries = 0;      // times it took records again
  std::uint64_t commit_rounds = 0;
  std::uint64_t commit_syncs = 0;
  std::uint64_t commit_acks = 0;
  WalStats wal;
  std::uint64_t folded_segments = 0;
};

// When Recover() lets the folding thread at the closed WAL segments it
// found: at once, or once StartFolding() is called (after the sessions are
// replayed, so that the fold does not take the replay's cores).
enum class FoldStart { kNow, kLater };

class Store {
 public:
  // Creates the directories. Throws IoError.
  explicit Store(StoreOptions options);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  bool enabled() const { return !options_.dir.empty(); }
  const StoreOptions& options() const { return options_; }

  // Reads everything back and opens the WAL (once, before serving; before
  // OpenSession). Damage:
  //  - a torn tail (a bad record with no good one after it in the file) of
  //    the newest WAL segment or of a session file is cut off (reported in
  //    torn);
  //  - a session file damaged in the middle, or unreadable: the session is
  //    quarantined;
  //  - a WAL segment damaged in the middle (or an older segment with a torn
  //    tail, or one that is unreadable): that segment and every later one
  //    are moved to quarantine/, and every session with a record in any of
  //    them is quarantined; the other sessions load;
  //  - a quarantined session's file is moved to quarantine/, its records
  //    found only in the WAL are written to quarantine/s-<n>.wal-records (a
  //    version 2 log), and a tombstone keeps its number taken.
  // Throws IoError when the data directory cannot be read.
  StoreRecovery Recover(FoldStart fold = FoldStart::kNow);
  // Wakes the folding thread for the closed segments (after
  // Recover(FoldStart::kLater)).
  void StartFolding();
  // The log of a new session (its first record: the create), or of one
  // reloaded from the store holding `records` already. Throws IoError.
  std::shared_ptr<DurableLog> OpenSession(const std::string& name,
                                          std::size_t records = 0);
  // A new job log holding `first` (synced unless the policy is none).
  // Throws IoError.
  std::shared_ptr<DurableLog> CreateJobLog(const std::string& name,
                                           std::string_view first);
  // Sets a session or job aside into quarantine/ (its replay failed).
  void Quarantine(LogKind kind, const std::string& name,
                  const std::string& reason);
  std::vector<std::string> quarantined() const;
  // Commits what is pending (with interval: one last fdatasync), stops the
  // background threads.
  void Stop();
  StoreStats stats() const;
  // The records of a live session or job as they are on disk now (a torn
  // tail, the record being written, left out). Throws IoError.
  std::vector<std::string> ReadRecords(LogKind kind,
                                       const std::string& name) const;
  // Whether the WAL refuses records now (after a failed write or sync,
  // until the retry starts a new segment).
  bool refusing_writes() const { return wal_broken(); }
  // One retry: a new WAL segment if the WAL is broken (the healer thread
  // runs it every second). Returns whether the WAL takes records.
  bool TryReopen();
  // Folds every closed WAL segment into the session files and deletes it
  // (the folding thread does this after each roll). A failure is logged
  // and leaves the segment for the next try.
  void FoldClosedSegments();

 private:
  friend class WalSessionLog;
  struct Recovering;

  // For WalSessionLog: writes the record to the WAL and acknowledges it
  // under the policy. Throws IoError.
  void AppendSession(std::uint64_t session, std::string_view record,
                     AckCallback ack);
  // For WalSessionLog, before a snapshot: every record written so far made
  // durable (always and batch; the others acknowledge at the write).
  // Throws IoError.
  void SyncWritten();
  std::uint64_t wal_position() const { return wal_->written(); }
  bool wal_broken() const { return wal_ && wal_->broken(); }

  std::filesystem::path Directory(const char* name) const;
  std::filesystem::path SessionPath(std::uint64_t number) const;
  bool sync() const { return options_.fsync != FsyncPolicy::kNone; }
  std::shared_ptr<SessionFile> FileOf(std::uint64_t number);
  // quarantine/<file>, or with ".1", ".2" ... when that is taken.
  std::filesystem::path QuarantinePath(const std::string& file) const;
  // A file into quarantine/ (as its own name, or `as`).
  void MoveAside(const std::filesystem::path& path, const std::string& as = "");
  void Report(const std::string& name, const std::string& reason,
              StoreRecovery* report);
  // `wal_payloads`: its records found only in the WAL (EncodeLsnPayload).
  void QuarantineSession(std::uint64_t number, const std::string& reason,
                         const std::vector<std::string>& wal_payloads,
                         std::uint64_t covering_lsn);
  std::vector<LsnRecord> WalRecordsOf(std::uint64_t number,
                                      std::uint64_t after) const;

  // Recovery steps (store_recovery.cpp).
  void MigrateLegacyLogs(StoreRecovery* report);
  void ReadSessionFiles(Recovering* state, StoreRecovery* report);
  void ReadWal(Recovering* state, StoreRecovery* report);
  void QuarantineWalFrom(
      const std::vector<std::pair<std::uint64_t, std::filesystem::path>>&
          segments,
      std::size_t damaged, const std::string& problem,
      std::string_view damaged_bytes, Recovering* state, StoreRecovery* report);
  void LoadSessions(Recovering* state, StoreRecovery* report);
  void RecoverJobs(StoreRecovery* report);
  void OpenWal(Recovering* state, FoldStart fold);

  void IntervalSync();

  const StoreOptions options_;
  std::unique_ptr<ThreadPool> fold_pool_;
  std::unique_ptr<BackgroundLoop> folder_;
  std::unique_ptr<Wal> wal_;
  std::unique_ptr<GroupCommitter> committer_;  // kBatch only
  std::unique_ptr<BackgroundLoop> syncer_;     // kInterval only
  std::unique_ptr<BackgroundLoop> healer_;     // retries a broken WAL
  std::atomic<bool> was_broken_{false};        // the healer's last look
  std::atomic<std::uint64_t> rounds_{0};       // of always and interval
  std::atomic<std::uint64_t> acks_{0};
  std::atomic<std::uint64_t> folded_{0};
  mutable std::mutex fold_mutex_;  // a fold, or a read of the WAL
  mutable std::mutex mutex_;       // files_, quarantined_
  std::map<std::uint64_t, std::shared_ptr<SessionFile>> files_;
  std::vector<std::string> quarantined_;
};

}  // namespace sigmad::server
