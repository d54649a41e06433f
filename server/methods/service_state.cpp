#include "methods/service_state.h"

#include <algorithm>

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
  return session;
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
                      "permissions; the session takes no more changes "
                      "until the daemon restarts)");
}

}  // namespace sigmad::server
