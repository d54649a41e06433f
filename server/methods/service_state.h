// What the method families share (the registry, the store, the pools, the
// counters, the options), owned by Service and handed to each family by
// reference; and the few steps every family takes with it: finding a
// session, running work on its queue, failing a call.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "asio.h"  // first: <utility> before Asio
#include "job_runner.h"
#include "methods/latency_window.h"
#include "service.h"
#include "session_registry.h"
#include "sigmad/proto/dispatcher.h"
#include "store.h"

namespace sigmad::server {

struct ServiceState {
  using Clock = std::chrono::steady_clock;

  explicit ServiceState(const ServiceOptions& o);

  ServiceOptions options;
  Store store;
  asio::thread_pool compute;  // the sessions' queues run here
  SessionRegistry registry;
  JobRunner jobs;
  Clock::time_point started;
  std::atomic<std::uint64_t> requests{0};
  std::atomic<std::uint64_t> errors{0};
  std::atomic<std::uint64_t> updates{0};  // smoother updates
  LatencyWindow latency;
  std::mutex mutex;         // guards sinks and shutdown
  std::mutex reload_mutex;  // one Reload at a time
  // Each connection's notification sink, for job.subscribe.
  std::map<std::uint64_t, std::weak_ptr<NotificationSink>> sinks;
  std::function<void()> shutdown;  // after server.shutdown was answered

  // A queue for a new session, on the compute pool.
  std::shared_ptr<SessionQueue> NewQueue();
  // Throws RpcError (-32001 unknown session) for an id not open. A session
  // holding a change the store refused is reloaded from the store first
  // (Reload).
  std::shared_ptr<Session> RequireSession(const std::string& id);
  // `stale` again as the store holds it: a new Session under its id,
  // replayed from its stored records on its queue, takes its place in the
  // registry (what was not stored is gone with the old one). Throws
  // RpcError (-32603) when its records cannot be read.
  std::shared_ptr<Session> Reload(const std::shared_ptr<Session>& stale);
  // Throws RpcError (-32603) for a session that holds a change the store
  // refused (a request queued on it before it was reloaded).
  void RequireCurrent(const Session& s) const;
  // Counts the error and answers r with it.
  void Fail(Responder& r, std::exception_ptr e);

  // Runs f(session) on the session's queue; its value is the result.
  template <typename F>
  void OnSession(const std::string& id, Responder r, F f) {
    std::shared_ptr<Session> session = RequireSession(id);
    session->Post([this, session, r, f = std::move(f)]() mutable {
      try {
        RequireCurrent(*session);
        r.Result(f(*session));
      } catch (...) {
        Fail(r, std::current_exception());
      }
    });
  }
};

// A record could not be written: nothing is acknowledged.
RpcError StorageError(const std::exception& e);

}  // namespace sigmad::server
