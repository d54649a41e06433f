#include "methods/service_state.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "methods/session_replay.h"
#include "numbered_id.h"
#include "sigmad/error.h"
#include "stored_record.h"

namespace sigmad::server {

ServiceState::ServiceState(const ServiceOptions& o)
    : options(o),
      store(o.store),
      compute(static_cast<std::size_t>(std::max(1, o.compute_threads))),
      registry(o.max_sessions, o.memory),
      jobs(o.job_threads, &store),
      started(Clock::now()) {}

std::shared_ptr<SessionQueue> ServiceState::NewQueue() {
  return std::make_shared<SessionQueue>(
      [executor = compute.get_executor()](std::function<void()> task) {
        asio::post(executor, std::move(task));
      });
}

std::shared_ptr<Session> ServiceState::RequireSession(const std::string& id) {
  std::shared_ptr<Session> session = registry.Get(id);
  if (!session) {
    throw RpcError(RpcErrorCode::kUnknownSession,
                   "no session \"" + id +
                       "\" (session.list shows the open "
                       "ones)",
                   {{"session", id}});
  }
  if (session->log() != nullptr && session->log()->stale()) {
    return Reload(session);
  }
  return session;
}

std::shared_ptr<Session> ServiceState::Reload(
    const std::shared_ptr<Session>& stale) {
  std::lock_guard<std::mutex> lock(reload_mutex);
  const std::string id = stale->id();
  std::shared_ptr<Session> now = registry.Get(id);
  if (now != stale) return now != nullptr ? now : RequireSession(id);
  auto records = std::make_shared<std::vector<std::string>>();
  std::shared_ptr<Session> fresh;
  try {
    *records = store.ReadRecords(LogKind::kSession, id);
    if (records->empty()) throw IoError("it has no stored record");
    const nlohmann::json first = DecodeStoredRecord(records->front());
    const bool snapshot = first.value("op", "") == "snapshot";
    const nlohmann::json& params = first.at(snapshot ? "create" : "params");
    fresh = registry.Restore(ParseNumberedId(id, 's').value(),
                             ParseSessionCreateParams(params), NewQueue());
    fresh->AttachLog(store.OpenSession(id, records->size()), params);
  } catch (const std::exception& e) {
    throw RpcError(RpcErrorCode::kInternalError,
                   "session " + id +
                       " holds a change that was not stored, and cannot be "
                       "reloaded from the store: " +
                       e.what(),
                   {{"session", id}});
  }
  fresh->Post([this, fresh, records] {
    try {
      Replay(*fresh,
             std::vector<std::string_view>(records->begin(), records->end()));
    } catch (const std::exception& e) {
      const std::string reason = std::string("reload failed: ") + e.what();
      registry.Close(fresh->id());
      store.Quarantine(LogKind::kSession, fresh->id(), reason);
    }
  });
  stale->Post([stale] { stale->ReleaseMemory(); });
  spdlog::warn(
      "session={} reloaded from the store ({} records): a change it held "
      "was not stored",
      id, records->size());
  return fresh;
}

void ServiceState::RequireCurrent(const Session& s) const {
  if (s.log() != nullptr && s.log()->stale()) {
    throw RpcError(RpcErrorCode::kInternalError,
                   "session " + s.id() +
                       " was reloaded from the store after a change it held "
                       "could not be stored; send the request again",
                   {{"session", s.id()}});
  }
}

void ServiceState::Fail(Responder& r, std::exception_ptr e) {
  ++errors;
  r.Fail(std::move(e));
}

RpcError StorageError(const std::exception& e) {
  return RpcError(RpcErrorCode::kInternalError,
                  std::string("the request was applied but could not be "
                              "stored, so it is not acknowledged: ") +
                      e.what() +
                      " (check the data directory's free space and "
                      "permissions; the session goes back to what is "
                      "stored, and the store takes writes again by itself "
                      "once a write succeeds: server.stats store.state)");
}

}  // namespace sigmad::server
