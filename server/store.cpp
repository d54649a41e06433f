#include "store.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <optional>
#include <span>
#include <system_error>
#include <utility>

#include "file_log.h"
#include "numbered_id.h"
#include "sigmad/error.h"
#include "wal_record.h"
#include "wal_session_log.h"

namespace sigmad::server {

namespace {

void CreateDirectory(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    // A volume the daemon's user may not write (a bind mount owned by
    // root, for one): say who it runs as, so the fix is one chown away.
    const std::string who =
        ec == std::errc::permission_denied
            ? " (sigmad runs as uid " + std::to_string(::getuid()) + ", gid " +
                  std::to_string(::getgid()) +
                  ": give that user the data directory, e.g. chown -R " +
                  std::to_string(::getuid()) + ":" +
                  std::to_string(::getgid()) + " on it)"
            : std::string();
    throw IoError("cannot create directory " + dir.string() + ": " +
                  ec.message() + who);
  }
}

std::uint64_t NumberOrThrow(const std::string& name, char prefix) {
  const std::optional<std::uint64_t> number = ParseNumberedId(name, prefix);
  if (!number) throw IoError("not a stored name: " + name);
  return *number;
}

}  // namespace

std::string StoreOptions::Validate() const {
  if (compact_records < 2) return "compact_records must be at least 2";
  if (fsync_interval_ms < 1 || fsync_interval_ms > 60000) {
    return "fsync_interval_ms must be within 1 to 60000";
  }
  if (segment_bytes < 4096) return "segment_bytes must be at least 4096";
  if (reopen_interval_ms < 1 || reopen_interval_ms > 60000) {
    return "reopen_interval_ms must be within 1 to 60000";
  }
  return "";
}

Store::Store(StoreOptions options) : options_(std::move(options)) {
  if (!enabled()) return;
  if (const std::string problem = options_.Validate(); !problem.empty()) {
    throw InvalidArgumentError("store options: " + problem);
  }
  CreateDirectory(Directory("wal"));
  CreateDirectory(Directory("sessions"));
  CreateDirectory(Directory("jobs"));
  CreateDirectory(Directory("quarantine"));
}

Store::~Store() { Stop(); }

void Store::Stop() {
  if (healer_) healer_->Stop();
  if (syncer_) syncer_->Stop();
  if (committer_) committer_->Stop();
  if (folder_) folder_->Stop();
  // What the last interval left unsynced.
  if (wal_ && options_.fsync == FsyncPolicy::kInterval) IntervalSync();
}

StoreStats Store::stats() const {
  StoreStats out;
  if (!wal_) return out;
  out.wal = wal_->stats();
  out.refusing_writes = out.wal.broken;
  out.last_error = wal_->last_error();
  out.write_failures = out.wal.failures;
  out.recoveries = out.wal.recoveries;
  out.commit_syncs = out.wal.syncs;
  out.commit_rounds = committer_ ? committer_->stats().rounds : rounds_.load();
  out.commit_acks = acks_.load();
  out.folded_segments = folded_.load();
  return out;
}

std::filesystem::path Store::Directory(const char* name) const {
  return std::filesystem::path(options_.dir) / name;
}

std::filesystem::path Store::SessionPath(std::uint64_t number) const {
  return Directory("sessions") / ("s-" + std::to_string(number) + ".snap");
}

std::shared_ptr<SessionFile> Store::FileOf(std::uint64_t number) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::shared_ptr<SessionFile>& file = files_[number];
  if (!file) {
    file = std::make_shared<SessionFile>(SessionPath(number), sync(),
                                         std::nullopt, 0);
  }
  return file;
}

std::shared_ptr<DurableLog> Store::OpenSession(const std::string& name,
                                               std::size_t records) {
  if (!wal_) throw IoError("the store was not recovered before use");
  const std::uint64_t number = NumberOrThrow(name, 's');
  return std::make_shared<WalSessionLog>(*this, number, FileOf(number),
                                         records);
}

void Store::AppendSession(std::uint64_t session, std::string_view record,
                          AckCallback ack) {
  const std::uint64_t lsn = wal_->Append(session, record);
  switch (options_.fsync) {
    case FsyncPolicy::kAlways:
      if (wal_->SyncThrough(lsn)) ++rounds_;
      break;
    case FsyncPolicy::kBatch:
      committer_->Enqueue(
          lsn, [this, lsn, ack = std::move(ack)](std::exception_ptr e) {
            // A round synced after a failure dropped this record.
            if (!e && wal_->Dropped(lsn)) {
              e = std::make_exception_ptr(
                  IoError("the record was dropped when a write or sync of "
                          "the write-ahead log failed"));
            }
            ++acks_;
            ack(e);
          });
      return;
    case FsyncPolicy::kInterval:
    case FsyncPolicy::kNone:
      break;
  }
  ++acks_;
  ack(nullptr);
}

void Store::SyncWritten() {
  if (options_.fsync == FsyncPolicy::kAlways ||
      options_.fsync == FsyncPolicy::kBatch) {
    wal_->SyncThrough(wal_->written());
  }
}

bool Store::TryReopen() {
  if (!wal_) return true;
  if (!wal_->broken()) {
    was_broken_.store(false);
    return true;
  }
  if (!was_broken_.exchange(true)) {
    spdlog::error(
        "the WAL refuses writes: {}; unacknowledged records were dropped, "
        "a new segment is tried every second",
        wal_->last_error());
  }
  try {
    wal_->Reopen();
  } catch (const std::exception& e) {
    spdlog::debug("the WAL still cannot take writes: {}", e.what());
    return false;
  }
  was_broken_.store(false);
  spdlog::warn("the WAL takes writes again (a new segment from lsn {})",
               wal_->written() + 1);
  return true;
}

void Store::IntervalSync() {
  if (wal_->broken()) return;
  try {
    if (wal_->SyncThrough(wal_->written())) ++rounds_;
  } catch (const std::exception& e) {
    spdlog::error(
        "fdatasync of the WAL failed: {}; writes are refused until "
        "a new segment can be written",
        e.what());
  }
}

std::shared_ptr<DurableLog> Store::CreateJobLog(const std::string& name,
                                                std::string_view first) {
  const std::string payload(first);
  const std::filesystem::path path = Directory("jobs") / (name + ".log");
  std::shared_ptr<LogWriter> writer =
      LogWriter::Create(path, std::span(&payload, 1), sync());
  if (sync()) SyncDirectory(Directory("jobs"));
  return std::make_shared<FileLog>(std::move(writer), 1, sync());
}

std::filesystem::path Store::QuarantinePath(const std::string& file) const {
  const std::filesystem::path dir = Directory("quarantine");
  std::filesystem::path target = dir / file;
  for (int i = 1; std::filesystem::exists(target); ++i) {
    target = dir / (file + "." + std::to_string(i));
  }
  return target;
}

void Store::MoveAside(const std::filesystem::path& path,
                      const std::string& as) {
  const std::filesystem::path target =
      QuarantinePath(as.empty() ? path.filename().string() : as);
  std::error_code ec;
  std::filesystem::rename(path, target, ec);
  if (ec) {
    spdlog::error("cannot move {} to {}: {}", path.string(), target.string(),
                  ec.message());
    return;
  }
  spdlog::error("moved {} to {}", path.string(), target.string());
}

void Store::Report(const std::string& name, const std::string& reason,
                   StoreRecovery* report) {
  spdlog::error("{} quarantined ({}); the others load", name, reason);
  std::lock_guard<std::mutex> lock(mutex_);
  quarantined_.push_back(name + ": " + reason);
  if (report != nullptr) report->quarantined.push_back(name + ": " + reason);
}

void Store::QuarantineSession(std::uint64_t number, const std::string& reason,
                              const std::vector<std::string>& wal_payloads,
                              std::uint64_t covering_lsn) {
  const std::string name = "s-" + std::to_string(number);
  std::shared_ptr<SessionFile> file = FileOf(number);
  if (std::filesystem::exists(file->path())) MoveAside(file->path());
  file->Detach();
  if (!wal_payloads.empty()) {
    LogWriter::Create(QuarantinePath(name + ".wal-records"), wal_payloads,
                      sync(), kSessionFileVersion);
  }
  // The tombstone keeps the number taken and covers its WAL records.
  file->Replace(
      nlohmann::json{{"op", "quarantined"}, {"id", name}, {"reason", reason}}
          .dump(),
      covering_lsn);
}

void Store::Quarantine(LogKind kind, const std::string& name,
                       const std::string& reason) {
  try {
    if (kind == LogKind::kJob) {
      MoveAside(Directory("jobs") / (name + ".log"));
    } else {
      const std::uint64_t number = NumberOrThrow(name, 's');
      // No fold may move its records while they are set aside.
      std::lock_guard<std::mutex> lock(fold_mutex_);
      const std::uint64_t after = FileOf(number)->covered();
      std::vector<std::string> payloads;
      for (const LsnRecord& record : WalRecordsOf(number, after)) {
        payloads.push_back(EncodeLsnPayload(record));
      }
      QuarantineSession(number, reason, payloads,
                        wal_ ? wal_->written() : after);
    }
  } catch (const std::exception& e) {
    spdlog::error("cannot quarantine {}: {}", name, e.what());
  }
  Report(name, reason, nullptr);
}

std::vector<std::string> Store::quarantined() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return quarantined_;
}

std::vector<LsnRecord> Store::WalRecordsOf(std::uint64_t number,
                                           std::uint64_t after) const {
  std::vector<LsnRecord> out;
  if (!wal_) return out;
  for (const std::filesystem::path& segment : wal_->Segments()) {
    const LogContents contents = ReadLogFile(segment, kWalSegmentVersion);
    for (const std::string& payload : contents.records) {
      std::optional<WalRecord> record = DecodeWalPayload(payload);
      if (record && record->session == number && record->lsn > after) {
        out.push_back({record->lsn, std::move(record->json)});
      }
    }
  }
  return out;
}

std::vector<std::string> Store::ReadRecords(LogKind kind,
                                            const std::string& name) const {
  if (kind == LogKind::kJob) {
    LogContents contents = ReadLogFile(Directory("jobs") / (name + ".log"));
    if (contents.corruption) {
      throw IoError("log " + name + " is damaged at " + *contents.corruption);
    }
    return std::move(contents.records);
  }
  const std::uint64_t number = NumberOrThrow(name, 's');
  std::shared_ptr<SessionFile> file;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = files_.find(number);
    if (it == files_.end()) throw IoError("no stored session " + name);
    file = it->second;
  }
  // No fold may move records from the WAL into the file in between.
  std::lock_guard<std::mutex> lock(fold_mutex_);
  std::vector<LsnRecord> records = file->Read();
  const std::uint64_t covered = records.empty() ? 0 : records.back().lsn;
  for (LsnRecord& record : WalRecordsOf(number, covered)) {
    records.push_back(std::move(record));
  }
  std::vector<std::string> out;
  out.reserve(records.size());
  for (LsnRecord& record : records) out.push_back(std::move(record.json));
  return out;
}

void Store::FoldClosedSegments() {
  std::lock_guard<std::mutex> lock(fold_mutex_);
  for (const std::filesystem::path& segment : wal_->Closed()) {
    try {
      const LogContents contents = ReadLogFile(segment, kWalSegmentVersion);
      if (contents.corruption) {
        throw IoError("damaged at " + *contents.corruption +
                      " (a restart quarantines it)");
      }
      std::map<std::uint64_t, std::vector<LsnRecord>> by_session;
      for (const std::string& payload : contents.records) {
        std::optional<WalRecord> record = DecodeWalPayload(payload);
        if (!record) throw IoError("a record too short to name its session");
        by_session[record->session].push_back(
            {record->lsn, std::move(record->json)});
      }
      std::vector<std::pair<std::shared_ptr<SessionFile>,
                            const std::vector<LsnRecord>*>>
          work;
      for (const auto& [number, records] : by_session) {
        work.emplace_back(FileOf(number), &records);
      }
      std::atomic<bool> created{false};
      fold_pool_->ParallelFor(work.size(), [&](std::size_t i, int) {
        bool made = false;
        work[i].first->Fold(*work[i].second, &made);
        if (made) created.store(true);
      });
      if (created.load() && sync()) SyncDirectory(Directory("sessions"));
      wal_->Remove(segment);
      ++folded_;
      spdlog::debug("folded WAL segment {} into {} session files",
                    segment.filename().string(), work.size());
    } catch (const std::exception& e) {
      spdlog::error("cannot fold WAL segment {}: {}; it stays",
                    segment.string(), e.what());
      return;
    }
  }
}

}  // namespace sigmad::server
