#include "store.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <optional>
#include <string_view>
#include <system_error>
#include <utility>

#include "numbered_id.h"
#include "sigmad/error.h"

namespace sigmad::server {

using nlohmann::json;

namespace {

constexpr const char* kLogSuffix = ".log";

char Prefix(LogKind kind) { return kind == LogKind::kSession ? 's' : 'j'; }

// "s-12.log" → 12 for kind kSession; nullopt for anything else.
std::optional<std::uint64_t> NumberOf(const std::filesystem::path& file,
                                      LogKind kind) {
  const std::string name = file.filename().string();
  const std::string_view id(name);
  const std::string_view suffix = kLogSuffix;
  if (!id.ends_with(suffix)) return std::nullopt;
  return ParseNumberedId(id.substr(0, id.size() - suffix.size()), Prefix(kind));
}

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

}  // namespace

std::string StoreOptions::Validate() const {
  if (compact_records < 2) return "compact_records must be at least 2";
  return "";
}

DurableLog::DurableLog(Store& store, std::shared_ptr<LogWriter> writer,
                       std::size_t records)
    : store_(store), writer_(std::move(writer)), records_(records) {}

std::uint64_t DurableLog::bytes() const { return writer_->bytes(); }

void DurableLog::Append(std::string_view record, AckCallback ack) {
  if (broken_->load()) {
    throw IoError("the log " + writer_->path().string() +
                  " failed an earlier write; restart the daemon to reload "
                  "what it holds");
  }
  try {
    writer_->Append(record);
    ++records_;
    switch (store_.options_.fsync) {
      case FsyncPolicy::kAlways:
        writer_->Sync();
        break;
      case FsyncPolicy::kBatch:
        // After a failed fdatasync the kernel may have dropped the pages:
        // later syncs prove nothing, so the log takes no more.
        store_.committer_->Enqueue(
            writer_,
            [broken = broken_, ack = std::move(ack)](std::exception_ptr e) {
              if (e) broken->store(true);
              ack(e);
            });
        return;
      case FsyncPolicy::kNone:
        break;
    }
  } catch (...) {
    broken_->store(true);
    throw;
  }
  ack(nullptr);
}

void DurableLog::Rewrite(std::string_view record) {
  const std::string payload(record);
  try {
    writer_ =
        ReplaceLogFile(writer_->path(), std::span(&payload, 1), store_.sync());
  } catch (...) {
    broken_->store(true);
    throw;
  }
  records_ = 1;
}

Store::Store(StoreOptions options) : options_(std::move(options)) {
  if (!enabled()) return;
  CreateDirectory(Directory(LogKind::kSession));
  CreateDirectory(Directory(LogKind::kJob));
  CreateDirectory(std::filesystem::path(options_.dir) / "quarantine");
  if (options_.fsync == FsyncPolicy::kBatch) {
    committer_ = std::make_unique<GroupCommitter>();
  }
}

Store::~Store() { Stop(); }

void Store::Stop() {
  if (committer_) committer_->Stop();
}

GroupCommitStats Store::commit_stats() const {
  return committer_ ? committer_->stats() : GroupCommitStats{};
}

std::filesystem::path Store::Directory(LogKind kind) const {
  return std::filesystem::path(options_.dir) /
         (kind == LogKind::kSession ? "sessions" : "jobs");
}

std::filesystem::path Store::PathOf(LogKind kind,
                                    const std::string& name) const {
  return Directory(kind) / (name + kLogSuffix);
}

std::vector<std::string> Store::ReadRecords(LogKind kind,
                                            const std::string& name) const {
  LogContents contents = ReadLogFile(PathOf(kind, name));
  if (contents.corruption) {
    throw IoError("log " + name + " is damaged at " + *contents.corruption);
  }
  return std::move(contents.records);
}

std::shared_ptr<DurableLog> Store::Create(LogKind kind, const std::string& name,
                                          std::string_view first) {
  const std::string payload(first);
  std::shared_ptr<LogWriter> writer =
      LogWriter::Create(PathOf(kind, name), std::span(&payload, 1), sync());
  if (sync()) SyncDirectory(Directory(kind));
  return std::make_shared<DurableLog>(*this, std::move(writer), 1);
}

void Store::MoveAside(const std::filesystem::path& path,
                      const std::string& name, const std::string& reason) {
  const std::filesystem::path dir =
      std::filesystem::path(options_.dir) / "quarantine";
  std::filesystem::path target = dir / path.filename();
  for (int i = 1; std::filesystem::exists(target); ++i) {
    target = dir / (path.filename().string() + "." + std::to_string(i));
  }
  std::error_code ec;
  std::filesystem::rename(path, target, ec);
  if (ec) {
    spdlog::error("cannot move {} to {}: {}", path.string(), target.string(),
                  ec.message());
  }
  spdlog::error("{} quarantined ({}): moved to {}; the other logs load", name,
                reason, target.string());
  std::lock_guard<std::mutex> lock(mutex_);
  quarantined_.push_back(name + ": " + reason);
}

void Store::Quarantine(LogKind kind, const std::string& name,
                       const std::string& reason) {
  MoveAside(PathOf(kind, name), name, reason);
}

std::vector<std::string> Store::quarantined() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return quarantined_;
}

void Store::RecoverKind(LogKind kind, std::vector<RecoveredLog>* out,
                        std::uint64_t* next, StoreRecovery* report) {
  std::vector<std::pair<std::uint64_t, std::filesystem::path>> files;
  for (const auto& entry :
       std::filesystem::directory_iterator(Directory(kind))) {
    const std::filesystem::path& path = entry.path();
    if (path.extension() == ".tmp") {
      // A rewrite that did not reach its rename: the log itself is intact.
      std::filesystem::remove(path);
      continue;
    }
    if (const std::optional<std::uint64_t> n = NumberOf(path, kind)) {
      files.emplace_back(*n, path);
    }
  }
  // Quarantined numbers stay taken.
  for (const auto& entry : std::filesystem::directory_iterator(
           std::filesystem::path(options_.dir) / "quarantine")) {
    if (const std::optional<std::uint64_t> n = NumberOf(
            entry.path().stem().extension() == ".log" ? entry.path().stem()
                                                      : entry.path(),
            kind)) {
      *next = std::max(*next, *n + 1);
    }
  }
  std::sort(files.begin(), files.end());
  for (const auto& [number, path] : files) {
    *next = std::max(*next, number + 1);
    const std::string name =
        std::string(1, Prefix(kind)) + "-" + std::to_string(number);
    LogContents contents;
    try {
      contents = ReadLogFile(path);
    } catch (const std::exception& e) {
      MoveAside(path, name, e.what());
      report->quarantined.push_back(name + ": " + e.what());
      continue;
    }
    if (contents.corruption) {
      const std::string reason = "damaged at " + *contents.corruption;
      MoveAside(path, name, reason);
      report->quarantined.push_back(name + ": " + reason);
      continue;
    }
    RecoveredLog log;
    log.name = name;
    try {
      for (const std::string& record : contents.records) {
        log.records.push_back(json::parse(record));
      }
    } catch (const json::exception& e) {
      const std::string reason =
          std::string("a record is not JSON: ") + e.what();
      MoveAside(path, name, reason);
      report->quarantined.push_back(name + ": " + reason);
      continue;
    }
    if (contents.torn_tail) {
      spdlog::warn("{}: dropped a torn tail of {} bytes (a write cut short)",
                   name, contents.file_bytes - contents.valid_bytes);
      report->torn.push_back(name);
    }
    if (log.records.empty()) {
      // Created but never acknowledged.
      std::filesystem::remove(path);
      continue;
    }
    if (log.records.front().value("op", "") == "closed") continue;
    log.log = std::make_shared<DurableLog>(
        *this, LogWriter::Open(path, contents.valid_bytes), log.records.size());
    out->push_back(std::move(log));
  }
}

StoreRecovery Store::Recover() {
  StoreRecovery report;
  if (!enabled()) return report;
  try {
    RecoverKind(LogKind::kSession, &report.sessions, &report.next_session,
                &report);
    RecoverKind(LogKind::kJob, &report.jobs, &report.next_job, &report);
  } catch (const std::filesystem::filesystem_error& e) {
    throw IoError(std::string("cannot read the data directory: ") + e.what());
  }
  return report;
}

}  // namespace sigmad::server
