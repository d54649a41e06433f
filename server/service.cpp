// Service: builds the shared state and the method families (methods/) and
// registers every method in one table.
#include "service.h"

#include <atomic>
#include <memory>
#include <utility>

#include "idle_cache_sweep.h"
#include "methods/learning_methods.h"
#include "methods/recovery.h"
#include "methods/server_methods.h"
#include "methods/service_state.h"
#include "methods/session_methods.h"

namespace sigmad::server {
namespace {

using nlohmann::json;
using Connection = std::shared_ptr<ConnectionState>;

// Makes dispatcher handlers of the families' methods, with or without the
// caller's connection. Each counts its request, and the errors thrown
// before it was handed on.
class Binder {
 public:
  explicit Binder(ServiceState& state) : state_(&state) {}

  template <typename Family>
  Handler operator()(Family& family,
                     void (Family::*method)(const json&, Responder)) const {
    return [state = state_, &family, method](const json& params,
                                             const Connection&, Responder r) {
      ++state->requests;
      try {
        (family.*method)(params, r);
      } catch (...) {
        ++state->errors;
        throw;
      }
    };
  }

  template <typename Family>
  Handler operator()(Family& family,
                     void (Family::*method)(const json&, const Connection&,
                                            Responder)) const {
    return [state = state_, &family, method](
               const json& params, const Connection& connection, Responder r) {
      ++state->requests;
      try {
        (family.*method)(params, connection, r);
      } catch (...) {
        ++state->errors;
        throw;
      }
    };
  }

 private:
  ServiceState* state_;
};

// One row of the method table.
struct Method {
  const char* name;
  Handler handler;
  bool public_method = false;  // answered before a successful hello
};
constexpr bool kPublic = true;

}  // namespace

struct Service::Impl {
  explicit Impl(const ServiceOptions& o)
      : state(o), sessions(state), learning(state), server(state) {}

  ServiceState state;
  SessionMethods sessions;
  LearningMethods learning;
  ServerMethods server;
  std::atomic<bool> stopped{false};
  std::unique_ptr<IdleCacheSweep> cache_sweep;  // options.cache_idle_s > 0
};

Service::Service(const ServiceOptions& options)
    : impl_(std::make_unique<Impl>(options)) {
  if (options.cache_idle_s > 0) {
    impl_->cache_sweep = std::make_unique<IdleCacheSweep>(
        impl_->state.registry, std::chrono::seconds(options.cache_idle_s));
  }
}

Service::~Service() { Stop(); }

void Service::BeginDrain() { impl_->state.jobs.ReleaseWaiters(); }

RecoverySummary Service::Recover() { return Recovery(impl_->state).Run(); }

void Service::Stop() {
  if (impl_->stopped.exchange(true)) return;
  impl_->cache_sweep.reset();  // posts to the pool no more
  impl_->state.jobs.Shutdown();
  // Pending job.wait timers would hold join() up to their timeout; the
  // transport is drained by now, so what is left has nobody to answer (the
  // session tasks the pool never runs are dropped with it: session_queue.h).
  impl_->state.compute.stop();
  impl_->state.compute.join();
  impl_->state.store.Stop();
}

void Service::AttachConnection(std::uint64_t id,
                               std::weak_ptr<NotificationSink> sink) {
  std::lock_guard<std::mutex> lock(impl_->state.mutex);
  impl_->state.sinks[id] = std::move(sink);
}

void Service::DetachConnection(std::uint64_t id) {
  std::lock_guard<std::mutex> lock(impl_->state.mutex);
  impl_->state.sinks.erase(id);
}

void Service::SetShutdownHandler(std::function<void()> handler) {
  std::lock_guard<std::mutex> lock(impl_->state.mutex);
  impl_->state.shutdown = std::move(handler);
}

void Service::Register(Dispatcher& dispatcher) {
  SessionMethods& session = impl_->sessions;
  LearningMethods& learn = impl_->learning;
  ServerMethods& server = impl_->server;
  const Binder bind(impl_->state);
  // Every method of PROTOCOL.md, and the family (methods/) that serves it.
  Method methods[] = {
      {"hello", bind(server, &ServerMethods::Hello), kPublic},
      {"session.create", bind(session, &SessionMethods::Create)},
      {"session.update", bind(session, &SessionMethods::Update)},
      {"session.estimate", bind(session, &SessionMethods::Estimate)},
      {"session.marginal", bind(session, &SessionMethods::Marginal)},
      {"session.info", bind(session, &SessionMethods::Info)},
      {"session.list", bind(session, &SessionMethods::List)},
      {"session.set_model", bind(session, &SessionMethods::SetModel)},
      {"session.close", bind(session, &SessionMethods::Close)},
      {"learn.gradient", bind(learn, &LearningMethods::LearnGradient)},
      {"learn.start", bind(learn, &LearningMethods::LearnStart)},
      {"job.get", bind(learn, &LearningMethods::JobGet)},
      {"job.wait", bind(learn, &LearningMethods::JobWait)},
      {"job.resume", bind(learn, &LearningMethods::JobResume)},
      {"job.cancel", bind(learn, &LearningMethods::JobCancel)},
      {"job.list", bind(learn, &LearningMethods::JobList)},
      {"job.subscribe", bind(learn, &LearningMethods::JobSubscribe)},
      {"model.get", bind(learn, &LearningMethods::ModelGet)},
      {"server.stats", bind(server, &ServerMethods::Stats)},
      {"server.shutdown", bind(server, &ServerMethods::Shutdown)},
  };
  for (Method& method : methods) {
    dispatcher.Register(method.name, std::move(method.handler),
                        method.public_method);
  }
  // session.update frames of the common shape skip the DOM.
  dispatcher.SetFastPath(
      [&session, &dispatcher](std::string_view frame, const Connection&,
                              std::function<void(std::string)>& send) {
        return session.FastUpdate(frame, dispatcher.options().max_depth, send);
      });
}

}  // namespace sigmad::server
