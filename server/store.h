// Durability (DESIGN.md §7): one append-only log per session and per job
// under the data directory,
//
//   <dir>/sessions/s-<n>.log   create | snapshot, then update, set_model ...
//   <dir>/jobs/j-<n>.log       spec, then checkpoint ..., result
//   <dir>/quarantine/          logs damaged mid-file, moved aside
//
// each record one JSON document in the framing of record_log.h. A request is
// acknowledged only after its record is written under the fsync policy. On
// start Recover() reads every log back: a torn tail is cut off with a
// warning, a log damaged in the middle is quarantined (the others load), and
// the records go back through the service's own update path. Rewrite()
// replaces a log by one record (a snapshot or a tombstone) atomically, so
// that replay is bounded by what a session holds, not by its history.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "group_commit.h"
#include "record_log.h"

namespace sigmad::server {

struct StoreOptions {
  // Empty: nothing is stored (sessions and jobs live in memory).
  std::string dir;
  FsyncPolicy fsync = FsyncPolicy::kBatch;
  // A session log is compacted to a snapshot once this many records follow
  // its first one.
  std::size_t compact_records = 10000;

  std::string Validate() const;
};

enum class LogKind { kSession, kJob };

class Store;

// One durable log; appended to by one thread at a time (a session's strand,
// a job's thread).
class DurableLog {
 public:
  DurableLog(Store& store, std::shared_ptr<LogWriter> writer,
             std::size_t records);

  // Writes `record`; `ack` runs once it is durable under the policy (at
  // once for always and none, on the commit thread for batch), with the
  // failure if the sync failed. Throws IoError when the record could not be
  // written (then `ack` is never called, and the log refuses further
  // appends: what is in memory is ahead of the disk).
  void Append(std::string_view record, AckCallback ack);
  // The log becomes this one record (temp file, fsync, rename, fsync dir).
  // Throws IoError; the log then refuses appends (on disk is either the old
  // log or the new one, both whole).
  void Rewrite(std::string_view record);
  // Records in the log (since the last Rewrite, which counts as one).
  std::size_t records() const { return records_; }
  bool broken() const { return broken_->load(); }
  std::uint64_t bytes() const;

 private:
  Store& store_;
  std::shared_ptr<LogWriter> writer_;
  std::size_t records_;
  // Shared with the commit thread's acknowledgements, which may outlive
  // this log.
  std::shared_ptr<std::atomic<bool>> broken_ =
      std::make_shared<std::atomic<bool>>(false);
};

struct RecoveredLog {
  std::string name;  // "s-3", "j-2"
  std::vector<nlohmann::json> records;
  std::shared_ptr<DurableLog> log;  // appends continue here
};

struct StoreRecovery {
  std::vector<RecoveredLog> sessions;  // by number; closed ones left out
  std::vector<RecoveredLog> jobs;
  std::uint64_t next_session = 1;  // above every number ever used here
  std::uint64_t next_job = 1;
  std::vector<std::string> torn;         // names whose torn tail was cut
  std::vector<std::string> quarantined;  // "name: reason"
};

class Store {
 public:
  // Creates the directories. Throws IoError.
  explicit Store(StoreOptions options);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  bool enabled() const { return !options_.dir.empty(); }
  const StoreOptions& options() const { return options_; }

  // Reads every log back (once, before serving).
  StoreRecovery Recover();
  // A new log holding `first` (durable under the policy on return).
  // Throws IoError.
  std::shared_ptr<DurableLog> Create(LogKind kind, const std::string& name,
                                     std::string_view first);
  // Moves a log aside into quarantine/ (its replay failed).
  void Quarantine(LogKind kind, const std::string& name,
                  const std::string& reason);
  std::vector<std::string> quarantined() const;
  // Commits what is pending.
  void Stop();
  GroupCommitStats commit_stats() const;
  // The records of a live log as they are on disk now (a torn tail, the
  // record being written, left out). Throws IoError.
  std::vector<std::string> ReadRecords(LogKind kind,
                                       const std::string& name) const;

 private:
  friend class DurableLog;
  std::filesystem::path Directory(LogKind kind) const;
  std::filesystem::path PathOf(LogKind kind, const std::string& name) const;
  bool sync() const { return options_.fsync != FsyncPolicy::kNone; }
  void RecoverKind(LogKind kind, std::vector<RecoveredLog>* out,
                   std::uint64_t* next, StoreRecovery* report);
  void MoveAside(const std::filesystem::path& path, const std::string& name,
                 const std::string& reason);

  const StoreOptions options_;
  std::unique_ptr<GroupCommitter> committer_;  // kBatch only
  mutable std::mutex mutex_;
  std::vector<std::string> quarantined_;
};

}  // namespace sigmad::server
