#include "methods/recovery.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <latch>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "methods/job_spec.h"
#include "methods/session_replay.h"
#include "numbered_id.h"
#include "sigmad/error.h"
#include "sigmad/proto/messages.h"
#include "stored_record.h"

namespace sigmad::server {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

RecoverySummary Recovery::Run() {
  const auto start = Clock::now();
  RecoverySummary summary;
  StoreRecovery stored = state_.store.Recover(FoldStart::kLater);
  spdlog::info("read the data directory in {:.3f} s; replaying",
               std::chrono::duration<double>(Clock::now() - start).count());
  summary.torn_tails = stored.torn.size();
  summary.migrated = stored.migrated;
  summary.quarantined = stored.quarantined;
  RecoverSessions(stored, &summary);
  RecoverJobs(stored, &summary);
  state_.store.StartFolding();
  summary.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return summary;
}

std::shared_ptr<Session> Recovery::RestoreSession(const RecoveredSession& log) {
  const json first = DecodeStoredRecord(log.records.front());
  const bool snapshot = first.value("op", "") == "snapshot";
  const json& params = first.at(snapshot ? "create" : "params");
  std::shared_ptr<Session> session = state_.registry.Restore(
      ParseNumberedId(log.name, 's').value(), ParseSessionCreateParams(params),
      state_.NewQueue());
  session->AttachLog(log.log, params);
  return session;
}

void Recovery::RecoverSessions(StoreRecovery& stored,
                               RecoverySummary* summary) {
  state_.registry.ReserveIds(stored.next_session);
  std::mutex failed_mutex;
  std::vector<std::pair<std::string, std::string>> failed;
  std::vector<std::shared_ptr<Session>> restored;
  std::latch done(static_cast<std::ptrdiff_t>(stored.sessions.size()));
  for (RecoveredSession& log : stored.sessions) {
    std::shared_ptr<Session> session;
    try {
      session = RestoreSession(log);
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(failed_mutex);
      failed.emplace_back(log.name, e.what());
      done.count_down();
      continue;
    }
    restored.push_back(session);
    session->Post([session, &log, &done, &failed, &failed_mutex] {
      try {
        Replay(*session, log.records);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(failed_mutex);
        failed.emplace_back(log.name,
                            std::string("replay failed: ") + e.what());
      }
      done.count_down();
    });
  }
  done.wait();
  for (const auto& [name, reason] : failed) {
    state_.registry.Close(name);
    state_.store.Quarantine(LogKind::kSession, name, reason);
    summary->quarantined.push_back(name + ": " + reason);
  }
  for (const std::shared_ptr<Session>& s : restored) {
    if (state_.registry.Get(s->id()) == s) {
      ++summary->sessions;
      summary->poses += s->poses();
    }
  }
}

void Recovery::RecoverJobs(const StoreRecovery& stored,
                           RecoverySummary* summary) {
  state_.jobs.ReserveIds(stored.next_job);
  for (const RecoveredLog& log : stored.jobs) {
    try {
      const json& first = log.records.front();
      if (first.value("op", "") != "spec") {
        throw IoError("the first record is not the job's spec");
      }
      std::shared_ptr<JobSpec> spec = JobSpecFromStored(first, log.name);
      const JobState state =
          state_.jobs.Restore(log.name, std::move(*spec), log.records, log.log);
      ++summary->jobs;
      if (state == JobState::kInterrupted) {
        ++summary->interrupted_jobs;
        spdlog::warn("job={} was interrupted; job.resume continues it",
                     log.name);
      }
    } catch (const std::exception& e) {
      const std::string reason = std::string("restore failed: ") + e.what();
      state_.store.Quarantine(LogKind::kJob, log.name, reason);
      summary->quarantined.push_back(log.name + ": " + reason);
    }
  }
}

}  // namespace sigmad::server
