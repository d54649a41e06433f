// Store::Recover(): session logs of the format before the WAL, the session
// files, the WAL, then the jobs (see store.h for what each damage does).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <optional>
#include <span>
#include <string_view>
#include <system_error>
#include <utility>

#include "file_log.h"
#include "numbered_id.h"
#include "sigmad/error.h"
#include "store.h"
#include "stored_record.h"
#include "wal_record.h"
#include "wal_session_log.h"

namespace sigmad::server {

using nlohmann::json;

struct Store::Recovering {
  struct Session {
    std::vector<LsnView> records;  // the file's
    std::vector<LsnView> wal;      // the WAL's after them
    std::uint64_t covered = 0;
    std::optional<std::string> quarantine;  // the reason
  };
  std::map<std::uint64_t, Session> sessions;
  std::uint64_t max_lsn = 0;
  std::uint64_t next_session = 1;
  std::vector<std::filesystem::path> live_segments;  // oldest first
  // The bytes the records view.
  std::vector<std::shared_ptr<const std::string>> buffers;
};

namespace {

// "s-12.snap", "s-12.log.1" → 12 for prefix 's'; nullopt if the name does
// not begin with the prefix, a dash and digits followed by a dot.
std::optional<std::uint64_t> LeadingNumber(const std::filesystem::path& file,
                                           char prefix) {
  const std::string name = file.filename().string();
  const std::size_t dot = name.find('.');
  if (dot == std::string::npos) return std::nullopt;
  return ParseNumberedId(std::string_view(name).substr(0, dot), prefix);
}

// The number of `file` if it is "<prefix>-<n><suffix>".
std::optional<std::uint64_t> NumberOf(const std::filesystem::path& file,
                                      char prefix, std::string_view suffix) {
  const std::string name = file.filename().string();
  if (!std::string_view(name).ends_with(suffix)) return std::nullopt;
  return ParseNumberedId(
      std::string_view(name).substr(0, name.size() - suffix.size()), prefix);
}

std::vector<std::filesystem::path> Entries(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    out.push_back(entry.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Whatever records can still be read in a damaged segment.
std::vector<WalRecord> SalvageWalRecords(std::string_view bytes) {
  std::vector<WalRecord> out;
  std::size_t at = std::min(bytes.size(), kLogHeaderBytes);
  for (;;) {
    const LogContents part = ParseRecords(bytes, at);
    for (const std::string& payload : part.records) {
      if (std::optional<WalRecord> record = DecodeWalPayload(payload)) {
        out.push_back(std::move(*record));
      }
    }
    if (!part.corruption) return out;
    const std::optional<std::size_t> next =
        NextGoodRecord(bytes, part.valid_bytes);
    if (!next) return out;
    at = *next;
  }
}

}  // namespace

StoreRecovery Store::Recover(FoldStart fold) {
  StoreRecovery report;
  if (!enabled() || wal_) return report;
  fold_pool_ = std::make_unique<ThreadPool>(16);
  Recovering state;
  try {
    MigrateLegacyLogs(&report);
    ReadSessionFiles(&state, &report);
    ReadWal(&state, &report);
    LoadSessions(&state, &report);
    RecoverJobs(&report);
    for (const std::filesystem::path& path : Entries(Directory("quarantine"))) {
      if (const std::optional<std::uint64_t> n = LeadingNumber(path, 's')) {
        state.next_session = std::max(state.next_session, *n + 1);
      }
    }
  } catch (const std::filesystem::filesystem_error& e) {
    throw IoError(std::string("cannot read the data directory: ") + e.what());
  }
  report.next_session = state.next_session;
  report.buffers = std::move(state.buffers);
  OpenWal(&state, fold);
  return report;
}

void Store::MigrateLegacyLogs(StoreRecovery* report) {
  std::vector<std::filesystem::path> converted;
  for (const std::filesystem::path& path : Entries(Directory("sessions"))) {
    const std::optional<std::uint64_t> number = NumberOf(path, 's', ".log");
    if (!number) continue;
    const std::string name = "s-" + std::to_string(*number);
    if (std::filesystem::exists(SessionPath(*number))) {
      converted.push_back(path);  // migrated before, not removed yet
      continue;
    }
    LogContents contents;
    try {
      contents = ReadLogFile(path, kLogFormatVersion);
    } catch (const std::exception& e) {
      MoveAside(path);
      Report(name, e.what(), report);
      continue;
    }
    if (contents.corruption) {
      MoveAside(path);
      Report(name, "damaged at " + *contents.corruption, report);
      continue;
    }
    if (contents.torn_tail) {
      spdlog::warn("{}: dropped a torn tail of {} bytes (a write cut short)",
                   name, contents.file_bytes - contents.valid_bytes);
      report->torn.push_back(name);
    }
    if (!contents.records.empty()) {
      // lsn 0: before every WAL record.
      std::vector<std::string> payloads;
      for (std::string& record : contents.records) {
        payloads.push_back(EncodeLsnPayload({0, std::move(record)}));
      }
      ReplaceLogFile(SessionPath(*number), payloads, sync(),
                     kSessionFileVersion, /*sync_directory=*/false);
      ++report->migrated;
    }
    converted.push_back(path);
  }
  if (converted.empty()) return;
  // The new files are durable before the old ones go.
  if (sync()) SyncDirectory(Directory("sessions"));
  for (const std::filesystem::path& path : converted) {
    std::filesystem::remove(path);
  }
  spdlog::info("migrated {} session logs of the format before the WAL",
               report->migrated);
}

namespace {

// One session file as read: its records viewing `bytes`, or why not.
struct SessionFileRead {
  std::shared_ptr<std::string> bytes = std::make_shared<std::string>();
  LogView contents;
  std::vector<LsnView> records;
  std::optional<std::string> problem;
};

SessionFileRead ReadSessionFile(const std::filesystem::path& path) {
  SessionFileRead out;
  try {
    *out.bytes = ReadFileBytes(path);
    out.contents = ViewLog(*out.bytes, path.string(), kSessionFileVersion);
  } catch (const std::exception& e) {
    out.problem = e.what();
    return out;
  }
  if (out.contents.corruption) {
    out.problem = "damaged at " + *out.contents.corruption;
    return out;
  }
  out.records.reserve(out.contents.records.size());
  for (const std::string_view payload : out.contents.records) {
    const std::optional<LsnView> record = ViewLsnPayload(payload);
    if (!record) {
      out.problem = "a record is too short";
      return out;
    }
    out.records.push_back(*record);
  }
  return out;
}

}  // namespace

void Store::ReadSessionFiles(Recovering* state, StoreRecovery* report) {
  std::vector<std::pair<std::uint64_t, std::filesystem::path>> files;
  for (const std::filesystem::path& path : Entries(Directory("sessions"))) {
    if (path.extension() == ".tmp") {
      // A rewrite that did not reach its rename: the file itself is intact.
      std::filesystem::remove(path);
    } else if (const std::optional<std::uint64_t> number =
                   NumberOf(path, 's', ".snap")) {
      files.emplace_back(*number, path);
    }
  }
  // Read and checked in parallel (the files are independent), then taken
  // in order.
  std::vector<SessionFileRead> reads(files.size());
  fold_pool_->ParallelFor(files.size(), [&](std::size_t i, int) {
    reads[i] = ReadSessionFile(files[i].second);
  });
  for (std::size_t i = 0; i < files.size(); ++i) {
    const auto& [number, path] = files[i];
    SessionFileRead& read = reads[i];
    state->next_session = std::max(state->next_session, number + 1);
    const std::string name = "s-" + std::to_string(number);
    Recovering::Session& session = state->sessions[number];
    if (read.problem) {
      session.quarantine = std::move(read.problem);
      continue;
    }
    if (read.contents.torn_tail) {
      spdlog::warn("{}: dropped a torn tail of {} bytes (a write cut short)",
                   name, read.contents.file_bytes - read.contents.valid_bytes);
      report->torn.push_back(name);
    }
    if (read.records.empty()) {
      std::filesystem::remove(path);
      continue;
    }
    session.covered = read.records.back().lsn;
    session.records = std::move(read.records);
    state->buffers.push_back(std::move(read.bytes));
    state->max_lsn = std::max(state->max_lsn, session.covered);
    std::lock_guard<std::mutex> lock(mutex_);
    files_[number] =
        std::make_shared<SessionFile>(path, sync(), read.contents.valid_bytes,
                                      session.covered, read.contents.version);
  }
}

void Store::ReadWal(Recovering* state, StoreRecovery* report) {
  std::vector<std::pair<std::uint64_t, std::filesystem::path>> segments;
  for (const std::filesystem::path& path : Entries(Directory("wal"))) {
    if (const std::optional<std::uint64_t> lsn = Wal::SegmentLsn(path)) {
      segments.emplace_back(*lsn, path);
    }
  }
  std::sort(segments.begin(), segments.end());
  std::uint64_t last_lsn = 0;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const auto& [first_lsn, path] = segments[i];
    const bool newest = i + 1 == segments.size();
    state->max_lsn = std::max(state->max_lsn, first_lsn - 1);
    auto bytes = std::make_shared<std::string>();
    LogView contents;
    std::string problem;
    try {
      *bytes = ReadFileBytes(path);
      if (newest && bytes->size() < kLogHeaderBytes) {
        std::filesystem::remove(path);  // created, never written
        continue;
      }
      contents = ViewLog(*bytes, path.string(), kWalSegmentVersion);
    } catch (const std::exception& e) {
      problem = e.what();
    }
    if (problem.empty() && contents.corruption) {
      problem = "damaged at " + *contents.corruption;
    } else if (problem.empty() && contents.torn_tail && !newest) {
      problem = "a torn tail at offset " +
                std::to_string(contents.valid_bytes) +
                " in a segment older than the newest";
    }
    std::vector<WalView> records;
    records.reserve(contents.records.size());
    for (std::size_t k = 0; problem.empty() && k < contents.records.size();
         ++k) {
      const std::optional<WalView> record = ViewWalPayload(contents.records[k]);
      if (!record || record->lsn <= last_lsn || record->lsn < first_lsn) {
        problem = "record " + std::to_string(k) +
                  (record ? " is out of order" : " is too short");
      } else {
        last_lsn = record->lsn;
        records.push_back(*record);
      }
    }
    if (!problem.empty()) {
      QuarantineWalFrom(segments, i, problem, *bytes, state, report);
      return;
    }
    if (contents.torn_tail) {
      // Cut for good: were the cut undone by a machine crash, this segment
      // would be an older one with a torn tail (damage) at the next start.
      std::shared_ptr<LogWriter> cut =
          LogWriter::Open(path, contents.valid_bytes);
      if (sync()) cut->Sync();
      spdlog::warn(
          "wal/{}: dropped a torn tail of {} bytes (a write cut "
          "short)",
          path.filename().string(), contents.file_bytes - contents.valid_bytes);
      report->torn.push_back("wal/" + path.filename().string());
    }
    if (newest && records.empty()) {
      std::filesystem::remove(path);  // the new segment starts here again
      continue;
    }
    for (const WalView& record : records) {
      state->max_lsn = std::max(state->max_lsn, record.lsn);
      state->next_session = std::max(state->next_session, record.session + 1);
      Recovering::Session& session = state->sessions[record.session];
      if (record.lsn > session.covered) {
        session.wal.push_back({record.lsn, record.json});
      }
    }
    state->buffers.push_back(std::move(bytes));
    state->live_segments.push_back(path);
  }
}

void Store::QuarantineWalFrom(
    const std::vector<std::pair<std::uint64_t, std::filesystem::path>>&
        segments,
    std::size_t damaged, const std::string& problem,
    std::string_view damaged_bytes, Recovering* state, StoreRecovery* report) {
  const std::string segment = segments[damaged].second.filename().string();
  const std::string reason = "it needs records of the damaged WAL segment " +
                             segment + " or of a later one";
  for (std::size_t i = damaged; i < segments.size(); ++i) {
    std::string bytes;
    if (i == damaged) {
      bytes = damaged_bytes;
    } else {
      try {
        bytes = ReadFileBytes(segments[i].second);
      } catch (const std::exception&) {
      }
    }
    for (const WalRecord& record : SalvageWalRecords(bytes)) {
      state->max_lsn = std::max(state->max_lsn, record.lsn);
      state->next_session = std::max(state->next_session, record.session + 1);
      Recovering::Session& session = state->sessions[record.session];
      // A snapshot past the record covers it: the session needs none of it.
      if (!session.quarantine && record.lsn > session.covered) {
        session.quarantine = reason;
      }
    }
    MoveAside(segments[i].second,
              "wal-" + segments[i].second.filename().string());
  }
  Report("wal/" + segment,
         problem +
             " (it and the later segments moved to "
             "quarantine/)",
         report);
}

namespace {

// The op of a session's first record (nullopt with *problem set when it
// cannot be decoded); later records are decoded as they are replayed.
std::optional<std::string> FirstOp(const std::vector<LsnView>& file,
                                   const std::vector<LsnView>& wal,
                                   std::string* problem) {
  const std::vector<LsnView>& part = file.empty() ? wal : file;
  if (part.empty()) return std::string();
  try {
    const json first = DecodeStoredRecord(part.front().json);
    return first.is_object() ? first.value("op", "") : std::string();
  } catch (const std::exception& e) {
    *problem = e.what();
    return std::nullopt;
  }
}

}  // namespace

void Store::LoadSessions(Recovering* state, StoreRecovery* report) {
  for (auto& [number, session] : state->sessions) {
    const std::string name = "s-" + std::to_string(number);
    std::optional<std::string> reason = session.quarantine;
    std::string problem;
    std::optional<std::string> op;
    if (!reason) op = FirstOp(session.records, session.wal, &problem);
    if (!reason && !op) reason = problem;
    const bool any = !session.records.empty() || !session.wal.empty();
    if (!reason && any && *op != "create" && *op != "snapshot" &&
        *op != "closed" && *op != "quarantined") {
      reason =
          "its first record is not a create or a snapshot (op \"" + *op + "\")";
    }
    if (reason) {
      std::vector<std::string> payloads;
      for (const LsnView& record : session.wal) {
        payloads.push_back(EncodeLsnPayload(record.lsn, record.json));
      }
      QuarantineSession(number, *reason, payloads, state->max_lsn);
      Report(name, *reason, report);
      continue;
    }
    if (!any || *op == "closed" || *op == "quarantined") continue;
    RecoveredSession out;
    out.name = name;
    out.records.reserve(session.records.size() + session.wal.size());
    for (auto* part : {&session.records, &session.wal}) {
      for (const LsnView& record : *part) out.records.push_back(record.json);
      part->clear();
      part->shrink_to_fit();
    }
    out.log = std::make_shared<WalSessionLog>(*this, number, FileOf(number),
                                              out.records.size());
    report->sessions.push_back(std::move(out));
  }
}

void Store::RecoverJobs(StoreRecovery* report) {
  for (const std::filesystem::path& path : Entries(Directory("quarantine"))) {
    if (const std::optional<std::uint64_t> n = LeadingNumber(path, 'j')) {
      report->next_job = std::max(report->next_job, *n + 1);
    }
  }
  std::vector<std::pair<std::uint64_t, std::filesystem::path>> files;
  for (const std::filesystem::path& path : Entries(Directory("jobs"))) {
    if (path.extension() == ".tmp") {
      std::filesystem::remove(path);
    } else if (const std::optional<std::uint64_t> n =
                   NumberOf(path, 'j', ".log")) {
      files.emplace_back(*n, path);
    }
  }
  std::sort(files.begin(), files.end());
  for (const auto& [number, path] : files) {
    report->next_job = std::max(report->next_job, number + 1);
    const std::string name = "j-" + std::to_string(number);
    LogContents contents;
    std::string problem;
    try {
      contents = ReadLogFile(path);
    } catch (const std::exception& e) {
      problem = e.what();
    }
    if (problem.empty() && contents.corruption) {
      problem = "damaged at " + *contents.corruption;
    }
    RecoveredLog log;
    log.name = name;
    try {
      for (const std::string& record : contents.records) {
        log.records.push_back(json::parse(record));
      }
    } catch (const json::exception& e) {
      if (problem.empty())
        problem = std::string("a record is not JSON: ") + e.what();
    }
    if (!problem.empty()) {
      MoveAside(path);
      Report(name, problem, report);
      continue;
    }
    if (contents.torn_tail) {
      spdlog::warn("{}: dropped a torn tail of {} bytes (a write cut short)",
                   name, contents.file_bytes - contents.valid_bytes);
      report->torn.push_back(name);
    }
    if (log.records.empty()) {
      std::filesystem::remove(path);  // created but never acknowledged
      continue;
    }
    log.log =
        std::make_shared<FileLog>(LogWriter::Open(path, contents.valid_bytes),
                                  log.records.size(), sync());
    report->jobs.push_back(std::move(log));
  }
}

void Store::StartFolding() {
  if (folder_ && !wal_->Closed().empty()) folder_->Wake();
}

void Store::OpenWal(Recovering* state, FoldStart fold) {
  folder_ = std::make_unique<BackgroundLoop>([this] { FoldClosedSegments(); },
                                             std::nullopt);
  wal_ = std::make_unique<Wal>(
      Directory("wal"), options_.segment_bytes, sync(), state->max_lsn + 1,
      std::move(state->live_segments), [this] { folder_->Wake(); },
      /*write_at_sync=*/options_.fsync == FsyncPolicy::kBatch,
      /*acked_when_written=*/options_.fsync == FsyncPolicy::kInterval);
  if (options_.fsync == FsyncPolicy::kBatch) {
    committer_ = std::make_unique<GroupCommitter>(
        [this](std::uint64_t lsn) { return wal_->SyncThrough(lsn); });
  }
  if (options_.fsync == FsyncPolicy::kInterval) {
    syncer_ = std::make_unique<BackgroundLoop>(
        [this] { IntervalSync(); },
        std::chrono::milliseconds(options_.fsync_interval_ms));
  }
  healer_ = std::make_unique<BackgroundLoop>(
      [this] { TryReopen(); },
      std::chrono::milliseconds(options_.reopen_interval_ms));
  if (fold == FoldStart::kNow) StartFolding();
}

}  // namespace sigmad::server
