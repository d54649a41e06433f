#include "service.h"

#include <malloc.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <latch>
#include <map>
#include <mutex>
#include <optional>
#include <vector>

#include "asio.h"  // first: <utility> before Asio
#include "background_loop.h"
#include "compact_update.h"
#include "feature_check.h"
#include "numbered_id.h"
#include "process_memory.h"
#include "session_registry.h"
#include "session_snapshot.h"
#include "sigmad/error.h"
#include "sigmad/learn/gradient.h"
#include "sigmad/learn/model_parameters.h"
#include "sigmad/learn/tracking_loss.h"
#include "sigmad/proto/dataset_json.h"
#include "sigmad/proto/messages.h"
#include "sigmad/proto/model_json.h"
#include "sigmad/proto/update_frame.h"
#include "sigmad/util/process_cpu.h"
#include "stored_record.h"
#include "update_result.h"

namespace sigmad::server {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

bool SecretsEqual(const std::string& a, const std::string& b) {
  const std::size_t n = std::max(a.size(), b.size());
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= static_cast<unsigned char>(x ^ y);
  }
  // Keep the loop from being cut short.
  volatile unsigned char result = diff;
  return result == 0;
}

namespace {

// An update of at most this many poses and factors runs on the I/O thread
// that read it when its session is idle (~10 µs a pose on a d1 chain).
constexpr std::size_t kInlinePoses = 4;
constexpr std::size_t kInlineFactors = 16;

// Latencies of the recent updates, for percentiles.
class LatencyWindow {
 public:
  void Add(double us) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (samples_.size() < kCapacity) {
      samples_.push_back(us);
    } else {
      samples_[next_] = us;
    }
    next_ = (next_ + 1) % kCapacity;
  }
  json Percentiles() const {
    std::vector<double> sorted;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      sorted = samples_;
    }
    // Before the first update every figure is null (the same members).
    if (sorted.empty()) {
      return {{"p50", nullptr}, {"p99", nullptr}, {"max", nullptr}};
    }
    std::sort(sorted.begin(), sorted.end());
    auto at = [&](double q) {
      const std::size_t i = static_cast<std::size_t>(
          std::ceil(q * static_cast<double>(sorted.size())));
      return sorted[std::min(sorted.size() - 1, i == 0 ? 0 : i - 1)];
    };
    return {{"p50", at(0.5)}, {"p99", at(0.99)}, {"max", sorted.back()}};
  }

 private:
  static constexpr std::size_t kCapacity = 10000;
  mutable std::mutex mutex_;
  std::vector<double> samples_;
  std::size_t next_ = 0;
};

json EstimateToJson(const std::vector<PoseEstimate>& poses) {
  json out = json::array();
  for (const PoseEstimate& p : poses) {
    out.push_back({{"key", p.key}, {"pose", PoseToJson(p.pose)}});
  }
  return out;
}

// A record could not be written: nothing is acknowledged.
RpcError StorageError(const std::exception& e) {
  return RpcError(RpcErrorCode::kInternalError,
                  std::string("the request was applied but could not be "
                              "stored, so it is not acknowledged: ") +
                      e.what() +
                      " (check the data directory's free space and "
                      "permissions; the session takes no more changes "
                      "until the daemon restarts)");
}

json SessionSummary(const Session& s, std::size_t poses, std::size_t factors) {
  return {{"session", s.id()},
          {"name", s.name()},
          {"tags", s.tags()},
          {"poses", poses},
          {"factors", factors}};
}

}  // namespace

struct Service::Impl {
  explicit Impl(const ServiceOptions& o)
      : options(o),
        store(o.store),
        compute(static_cast<std::size_t>(std::max(1, o.compute_threads))),
        registry(o.max_sessions, o.memory),
        jobs(o.job_threads, &store),
        started(Clock::now()) {}

  ServiceOptions options;
  Store store;
  asio::thread_pool compute;
  SessionRegistry registry;
  JobRunner jobs;
  Clock::time_point started;
  std::atomic<std::uint64_t> requests{0};
  std::atomic<std::uint64_t> errors{0};
  std::atomic<std::uint64_t> updates{0};
  LatencyWindow latency;
  std::mutex mutex;
  std::map<std::uint64_t, std::weak_ptr<NotificationSink>> sinks;
  std::function<void()> shutdown;
  std::atomic<bool> stopped{false};
  // Gives idle sessions' caches back (options.cache_idle_s).
  std::unique_ptr<BackgroundLoop> cache_sweep;

  bool released_last_sweep = false;

  // Posts ReleaseCaches to every session idle for cache_idle_s that holds
  // caches. The bytes they free go back to malloc, not to the system: after
  // a sweep that released some (they have run by the next), malloc_trim
  // returns the free pages, so that the RSS falls too.
  void SweepIdleCaches() {
    if (released_last_sweep) malloc_trim(0);
    released_last_sweep = false;
    const std::chrono::seconds idle(options.cache_idle_s);
    for (const std::shared_ptr<Session>& s : registry.List(std::nullopt)) {
      if (s->IdleWithCaches(idle)) {
        s->Post([s] { s->ReleaseCaches(); });
        released_last_sweep = true;
      }
    }
  }

  std::shared_ptr<SessionQueue> NewQueue() {
    return std::make_shared<SessionQueue>(
        [executor = compute.get_executor()](std::function<void()> task) {
          asio::post(executor, std::move(task));
        });
  }

  std::shared_ptr<Session> RequireSession(const std::string& id) {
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

  void Fail(Responder& r, std::exception_ptr e) {
    ++errors;
    r.Fail(std::move(e));
  }

  // Runs f(session) on the session's queue; its value is the result.
  template <typename F>
  void OnSession(const std::string& id, Responder r, F f) {
    std::shared_ptr<Session> session = RequireSession(id);
    session->Post([this, session, r, f = std::move(f)]() mutable {
      try {
        r.Result(f(*session));
      } catch (...) {
        Fail(r, std::current_exception());
      }
    });
  }

  // For a request that changes the session: f(session) applies it and
  // returns the result as JSON text, which is sent once `record` is
  // durable. `short_task`: it may run on the calling (I/O) thread when the
  // session is idle.
  template <typename F>
  void OnSessionLogged(const std::string& id, Responder r, std::string record,
                       bool short_task, F f) {
    std::shared_ptr<Session> session = RequireSession(id);
    auto task = [this, session, r, record = std::move(record),
                 f = std::move(f)]() mutable {
      try {
        RequireWritable(*session);
        std::string result = f(*session);
        if (!store.enabled()) {
          r.ResultText(std::move(result));
          return;
        }
        auto reply = std::make_shared<std::string>(std::move(result));
        try {
          session->log()->Append(
              record, [this, r, reply](std::exception_ptr e) mutable {
                if (!e) {
                  r.ResultText(std::move(*reply));
                  return;
                }
                try {
                  std::rethrow_exception(e);
                } catch (const std::exception& failure) {
                  Fail(r, std::make_exception_ptr(StorageError(failure)));
                }
              });
        } catch (const std::exception& e) {
          throw StorageError(e);
        }
        if (CompactionDue(*session)) {
          // Its own task on the pool: a snapshot is too long to hold an I/O
          // thread for.
          session->Post([this, session] { MaybeCompact(*session); });
        }
      } catch (...) {
        Fail(r, std::current_exception());
      }
    };
    // Not a fixed-lag session's: any update may be the one that rebuilds
    // its window, milliseconds.
    if (short_task && !session->fixed_lag()) {
      session->RunHereOrPost(std::move(task));
    } else {
      session->Post(std::move(task));
    }
  }

  void RequireWritable(const Session& s) const {
    if (store.enabled() && (s.log() == nullptr || s.log()->broken())) {
      throw RpcError(RpcErrorCode::kInternalError,
                     "session " + s.id() +
                         " could not store an earlier change and takes no "
                         "more (restart the daemon to reload what is stored)",
                     {{"session", s.id()}});
    }
  }

  // Whether a long log is to be replaced by a snapshot. Not a fixed-lag
  // session's: a snapshot holds the whole stream, and it keeps only its
  // window (its log is replayed whole at a restart).
  bool CompactionDue(const Session& s) const {
    return !s.fixed_lag() && s.log()->records() > options.store.compact_records;
  }
  // Replaces a long log by a snapshot (on the session's queue).
  void MaybeCompact(Session& s) {
    if (!CompactionDue(s)) return;
    const auto start = Clock::now();
    try {
      s.log()->Rewrite(SessionSnapshot(s, s.create_params()).dump());
    } catch (const std::exception& e) {
      spdlog::error("session={} compaction failed: {}", s.id(), e.what());
      return;
    }
    spdlog::info("session={} compacted to a snapshot of {} poses in {:.1f} ms",
                 s.id(), s.poses(),
                 std::chrono::duration<double, std::milli>(Clock::now() - start)
                     .count());
  }

  std::vector<std::shared_ptr<Session>> Select(const Selection& selection,
                                               const std::string& path) {
    std::vector<std::shared_ptr<Session>> out;
    if (selection.tag) {
      out = registry.List(selection.tag);
      if (out.empty()) {
        throw InvalidArgumentError(path + ".tag: no open session has tag \"" +
                                   *selection.tag + "\"");
      }
    } else {
      for (const std::string& id : selection.sessions) {
        out.push_back(RequireSession(id));
      }
    }
    for (const std::shared_ptr<Session>& s : out) {
      if (s->fixed_lag() && !store.enabled()) {
        throw InvalidArgumentError(
            path + ": session " + s->id() + " is fixed-lag (it keeps " +
            s->lag_options().Describe() +
            ") and this --in-memory daemon keeps no log of the poses it "
            "dropped, while learning replays whole trajectories; learn "
            "from full-history sessions or from the dataset");
      }
    }
    return out;
  }

  // Copies the sessions' streams, each on its queue (a fixed-lag
  // session's from its log), then calls done with them in selection order
  // on the last queue to finish; or, when one cannot be had, answers r
  // with that error instead.
  void Gather(std::vector<std::shared_ptr<Session>> sessions, Responder r,
              std::function<void(std::vector<Trajectory>)> done) {
    struct State {
      std::vector<Trajectory> out;
      std::atomic<std::size_t> remaining;
      std::mutex mutex;
      std::exception_ptr error;  // the first failure
      std::function<void(std::vector<Trajectory>)> done;
    };
    auto state = std::make_shared<State>();
    state->out.resize(sessions.size());
    state->remaining = sessions.size();
    state->done = std::move(done);
    if (sessions.empty()) {
      state->done({});
      return;
    }
    for (std::size_t i = 0; i < sessions.size(); ++i) {
      std::shared_ptr<Session> session = sessions[i];
      session->Post([this, state, session, i, r]() mutable {
        try {
          state->out[i] =
              session->fixed_lag() ? StoredStream(*session) : session->stream();
          state->out[i].name = session->id();
        } catch (...) {
          std::lock_guard<std::mutex> lock(state->mutex);
          if (!state->error) state->error = std::current_exception();
        }
        if (--state->remaining != 0) return;
        if (state->error) {
          Fail(r, state->error);
        } else {
          state->done(std::move(state->out));
        }
      });
    }
  }

  // A fixed-lag session's whole stream, from its log: the records replayed
  // into a full-history session made with the same params but no lag.
  Trajectory StoredStream(const Session& s) const {
    const std::vector<std::string> records =
        store.ReadRecords(LogKind::kSession, s.id());
    const json first =
        records.empty() ? json() : DecodeStoredRecord(records.front());
    if (!first.is_object() || first.value("op", "") != "create") {
      throw IoError("the log of fixed-lag session " + s.id() +
                    " does not begin with its create record");
    }
    json params = first.at("params");
    if (json* smoother =
            params.contains("smoother") ? &params["smoother"] : nullptr;
        smoother != nullptr && smoother->is_object()) {
      smoother->erase("lag");
      smoother->erase("lag_batch");
      smoother->erase("lag_s");
      smoother->erase("lag_batch_s");
    }
    Session whole(s.id(), ParseSessionCreateParams(params),
                  SessionQueue::Inline());
    Replay(whole,
           std::vector<std::string_view>(records.begin(), records.end()));
    return whole.stream();
  }

  // ---------------------------------------------------------------- methods

  json Hello(const json& params, ConnectionState& connection) {
    const HelloParams hello = ParseHelloParams(params);
    if (!options.token.empty()) {
      if (!hello.token || !SecretsEqual(*hello.token, options.token)) {
        spdlog::warn("peer={} conn={} hello with a wrong or missing token",
                     connection.peer, connection.id);
        throw RpcError(RpcErrorCode::kUnauthorized,
                       "wrong or missing token: pass the server's token in "
                       "hello's \"token\"");
      }
    }
    connection.authenticated = true;
    const std::string client = hello.client.value_or("");
    spdlog::info("peer={} conn={} hello client={}", connection.peer,
                 connection.id, client);
    return {{"server", "sigmad"},
            {"version", kServerVersion},
            {"protocol", kProtocolVersion},
            {"limits",
             {{"max_frame_bytes", options.max_frame_bytes},
              {"max_depth", options.max_depth},
              {"max_sessions", options.max_sessions},
              {"max_connections", options.max_connections},
              {"max_batch", options.max_batch},
              {"max_session_bytes", options.memory.max_session_bytes},
              {"max_memory_bytes", options.memory.max_total_bytes},
              {"hello_timeout_s", options.hello_timeout_s},
              {"frame_timeout_s", options.frame_timeout_s},
              {"idle_timeout_s", options.idle_timeout_s}}},
            {"capabilities", {"sessions", "learn", "jobs"}}};
  }

  void SessionCreate(const json& params, Responder r) {
    SessionCreateParams input = ParseSessionCreateParams(params);
    std::shared_ptr<Session> session;
    try {
      session = registry.Create(std::move(input), NewQueue());
    } catch (const LimitError& e) {
      throw RpcError(RpcErrorCode::kLimitExceeded, e.what(), e.data());
    }
    spdlog::info("session={} created name={}", session->id(), session->name());
    json result = {{"session", session->id()}, {"name", session->name()}};
    if (!store.enabled()) {
      r.Result(std::move(result));
      return;
    }
    // The log is created on the session's queue, before any update.
    session->Post([this, session, r, params, result]() mutable {
      try {
        const json record = {
            {"op", "create"}, {"id", session->id()}, {"params", params}};
        std::shared_ptr<DurableLog> log = store.OpenSession(session->id());
        session->AttachLog(log, params);
        log->Append(record.dump(),
                    [this, session, r, result](std::exception_ptr e) mutable {
                      if (!e) {
                        r.Result(std::move(result));
                        return;
                      }
                      try {
                        std::rethrow_exception(e);
                      } catch (const std::exception& failure) {
                        FailCreate(*session, r, failure);
                      }
                    });
      } catch (const std::exception& e) {
        FailCreate(*session, r, e);
      }
    });
  }

  void FailCreate(const Session& session, Responder& r,
                  const std::exception& e) {
    registry.Close(session.id());
    Fail(r, std::make_exception_ptr(RpcError(
                RpcErrorCode::kInternalError,
                std::string("could not store the session's create record, so "
                            "no session was created: ") +
                    e.what() +
                    " (check the data directory's free space and "
                    "permissions)")));
  }

  // The strict path: params from the frame's DOM.
  void SessionUpdate(const json& params, Responder r) {
    SessionUpdateParams input = ParseSessionUpdateParams(params);
    std::string record = store.enabled() ? UpdateRecord(input, params) : "";
    ApplyUpdate(std::move(input), std::move(record), std::move(r));
  }

  // A session.update frame of the common shape read without a DOM
  // (update_frame.h); false, having done nothing, leaves the frame to the
  // strict path. Counted and answered as the strict path does.
  bool FastSessionUpdate(std::string_view frame, int max_depth,
                         std::function<void(std::string)>& send) {
    std::optional<UpdateFrame> parsed = ReadUpdateFrame(frame, max_depth);
    if (!parsed) return false;
    std::string record;
    if (store.enabled()) {
      std::optional<std::string> compact = EncodeCompactUpdate(parsed->params);
      // Stored as the JSON text of its params then, which the DOM has.
      if (!compact) return false;
      record = std::move(*compact);
    }
    ++requests;
    Responder r(std::move(parsed->id), false, std::move(send));
    try {
      ApplyUpdate(std::move(parsed->params), std::move(record), r);
    } catch (...) {
      Fail(r, std::current_exception());
    }
    return true;
  }

  void ApplyUpdate(SessionUpdateParams input, std::string record, Responder r) {
    // A few poses take microseconds: not worth a hand-off to the pool.
    const bool short_task = input.poses.size() <= kInlinePoses &&
                            input.factors.size() <= kInlineFactors;
    const std::string id = input.session;
    OnSessionLogged(
        id, r, std::move(record), short_task,
        [this, input = std::move(input)](Session& s) {
          const auto start = Clock::now();
          UpdateOutcome outcome;
          try {
            s.CheckGrowth(input.poses.size());
            outcome = s.Apply(input);
          } catch (const LimitError& e) {
            throw RpcError(RpcErrorCode::kLimitExceeded, e.what(), e.data());
          } catch (const IndeterminateSystemError& e) {
            throw RpcError(RpcErrorCode::kIndeterminate,
                           std::string(e.what()) +
                               " (the session is unchanged; add a measurement "
                               "that constrains the pose)",
                           {{"key", e.key()}, {"session", s.id()}});
          }
          const double us =
              std::chrono::duration<double, std::micro>(Clock::now() - start)
                  .count();
          updates += static_cast<std::uint64_t>(outcome.updates);
          if (outcome.updates > 0) latency.Add(us / outcome.updates);
          spdlog::debug("session={} update poses={} us={:.0f}", s.id(),
                        outcome.poses, us);
          return UpdateResultText(outcome, us);
        });
  }

  void SessionEstimate(const json& params, Responder r) {
    SessionEstimateParams p = ParseSessionEstimateParams(params);
    OnSession(p.session, r, [keys = std::move(p.keys)](Session& s) {
      return json{
          {"poses", EstimateToJson(s.Estimate(keys ? &*keys : nullptr))}};
    });
  }

  void SessionMarginal(const json& params, Responder r) {
    SessionMarginalParams p = ParseSessionMarginalParams(params);
    if (p.keys) {
      OnSession(p.session, r, [keys = std::move(*p.keys)](Session& s) {
        const std::vector<Matrix3> covariances = s.Marginals(keys);
        json marginals = json::array();
        for (std::size_t i = 0; i < keys.size(); ++i) {
          marginals.push_back(
              {{"key", keys[i]},
               {"covariance", MatrixToJson(Eigen::MatrixXd(covariances[i]))}});
        }
        return json{{"marginals", std::move(marginals)}};
      });
      return;
    }
    const Key key = p.key;
    OnSession(p.session, r, [key](Session& s) {
      return json{
          {"key", key},
          {"covariance", MatrixToJson(Eigen::MatrixXd(s.Marginal(key)))}};
    });
  }

  void SessionInfo(const json& params, Responder r) {
    OnSession(ParseSessionParams(params).session, r, [](Session& s) {
      json out = SessionSummary(s, s.poses(), s.factors());
      out["ground_truth"] = s.has_ground_truth();
      out["model"] = ModelToJson(s.model());
      out["error"] = s.poses() > 0 ? s.Error() : 0.0;
      out["updates"] = s.updates();
      out["memory_bytes"] = s.MeasureMemory();
      const FixedLagSmoother& smoother = s.smoother();
      out["lag"] = s.lag_options().lag;
      out["lag_s"] = s.lag_options().lag_s;
      out["first_kept"] = smoother.first_kept();
      out["marginalized_poses"] = smoother.marginalized_poses();
      out["marginalized_factors"] = smoother.marginalized_factors();
      return out;
    });
  }

  void SessionList(const json& params, Responder r) {
    const std::optional<std::string> tag = ParseSessionListParams(params).tag;
    std::vector<std::shared_ptr<Session>> sessions = registry.List(tag);
    // Counts are read on each session's queue.
    struct State {
      State(std::size_t n, Responder responder)
          : rows(n), remaining(n), r(std::move(responder)) {}
      std::vector<json> rows;
      std::atomic<std::size_t> remaining;
      Responder r;
    };
    auto state = std::make_shared<State>(sessions.size(), r);
    if (sessions.empty()) {
      r.Result({{"sessions", json::array()}});
      return;
    }
    for (std::size_t i = 0; i < sessions.size(); ++i) {
      std::shared_ptr<Session> s = sessions[i];
      s->Post([state, s, i] {
        state->rows[i] = SessionSummary(*s, s->poses(), s->factors());
        if (--state->remaining == 0) {
          state->r.Result({{"sessions", std::move(state->rows)}});
        }
      });
    }
  }

  void SessionSetModel(const json& params, Responder r) {
    SessionSetModelParams p = ParseSessionSetModelParams(params);
    auto model = std::make_shared<ObservationModel>(std::move(p.model));
    const std::string id = p.session;
    OnSession(id, r, [this, model](Session& s) {
      RequireWritable(s);
      try {
        s.SetModel(*model);
      } catch (const IndeterminateSystemError& e) {
        throw RpcError(RpcErrorCode::kIndeterminate,
                       std::string(e.what()) + " (the session is unchanged)",
                       {{"key", e.key()}, {"session", s.id()}});
      }
      // The history before the new model is replaced by a snapshot.
      if (store.enabled()) {
        try {
          s.log()->Rewrite(SessionSnapshot(s, s.create_params()).dump());
        } catch (const std::exception& e) {
          throw StorageError(e);
        }
      }
      spdlog::info("session={} set_model poses={}", s.id(), s.poses());
      return json{{"session", s.id()},
                  {"poses", s.poses()},
                  {"error", s.poses() > 0 ? s.Error() : 0.0}};
    });
  }

  void SessionClose(const json& params, Responder r) {
    const std::string id = ParseSessionParams(params).session;
    std::shared_ptr<Session> session = RequireSession(id);
    if (!registry.Close(id)) RequireSession(id);  // closed meanwhile
    spdlog::info("session={} closed", id);
    // After the updates queued before it, the session gives its memory
    // back and its log becomes a tombstone.
    session->Post([this, session, r]() mutable {
      session->ReleaseMemory();
      try {
        if (store.enabled() && session->log() != nullptr) {
          session->log()->Rewrite(
              json{{"op", "closed"}, {"id", session->id()}}.dump());
        }
        r.Result({{"closed", true}});
      } catch (const std::exception& e) {
        Fail(r, std::make_exception_ptr(RpcError(
                    RpcErrorCode::kInternalError,
                    "session " + session->id() +
                        " is closed, but its log could not be marked so and "
                        "it will come back after a restart: " +
                        e.what())));
      }
    });
  }

  void LearnGradient(const json& params, Responder r) {
    LearnGradientParams p = ParseLearnGradientParams(params);
    const Selection& train = p.train;
    auto model = std::make_shared<ObservationModel>(std::move(p.model));
    GradientOptions options;
    options.method = p.method;
    const LossMode loss = p.loss;
    const double lambda = p.lambda;
    std::vector<std::shared_ptr<Session>> sessions =
        Select(train, "params.train");
    Gather(
        std::move(sessions), r,
        [this, r, model, options, loss,
         lambda](std::vector<Trajectory> runs) mutable {
          auto shared =
              std::make_shared<std::vector<Trajectory>>(std::move(runs));
          try {
            jobs.Post([this, r, model, options, loss, lambda,
                       shared](ThreadPool& pool) mutable {
              try {
                for (const Trajectory& t : *shared) {
                  if (!t.has_ground_truth()) {
                    throw InvalidArgumentError(
                        "params.train: session " + t.name +
                        " lacks ground truth for some pose (send \"gt\" with "
                        "every pose)");
                  }
                }
                LearningProblem problem(
                    *shared, ModelParameters::ForTrajectories(*shared, *model));
                problem.loss = loss;
                problem.lambda = lambda;
                Eigen::VectorXd theta;
                try {
                  theta = problem.parameters.ToVector(*model);
                } catch (const Error& e) {
                  throw InvalidArgumentError(std::string("params.model: ") +
                                             e.what());
                }
                CheckFeaturesCarried(*shared, *model, problem.parameters,
                                     "params.model", "params.model");
                LearningWorkspace workspace(problem.smoother, pool.workers());
                const GradientResult g =
                    ComputeGradient(problem, theta, options, pool, workspace);
                json names = json::array();
                json gradient = json::array();
                for (int k = 0; k < problem.parameters.size(); ++k) {
                  names.push_back(problem.parameters.Name(k));
                  gradient.push_back(g.gradient[k]);
                }
                r.Result({{"loss", g.loss},
                          {"parameters", std::move(names)},
                          {"gradient", std::move(gradient)},
                          {"train",
                           ErrorsToJson(g.smoothed,
                                        GroundTruthHeadingsKnown(*shared))}});
              } catch (...) {
                Fail(r, std::current_exception());
              }
            });
          } catch (...) {
            Fail(r, std::current_exception());
          }
        });
  }

  // The job a learn.start asks for, without its streams. Throws
  // InvalidArgumentError.
  static std::shared_ptr<JobSpec> JobSpecFromParams(LearnStartParams p) {
    auto spec = std::make_shared<JobSpec>();
    TrainerOptions& o = spec->options;
    o.method = p.method;
    if (p.optimizer) o.optimizer = *p.optimizer;
    o.iterations = p.iterations;
    if (p.lr) o.learning_rate = *p.lr;
    o.anchor_weight = p.mle_prior;
    o.learn = std::move(p.learn);
    spec->init = std::move(p.init);
    spec->oracle = std::move(p.oracle);
    if (std::string problem = o.Validate(); !problem.empty()) {
      throw InvalidArgumentError("params: " + problem);
    }
    return spec;
  }

  static json TrajectoriesToJson(const std::vector<Trajectory>& runs) {
    Dataset dataset;
    dataset.trajectories = runs;
    return DatasetToJson(dataset);
  }

  void LearnStart(const json& params, Responder r) {
    LearnStartParams p = ParseLearnStartParams(params);
    const Selection train = p.train;
    const std::optional<Selection> test = p.test;
    std::shared_ptr<JobSpec> spec = JobSpecFromParams(std::move(p));
    std::vector<std::shared_ptr<Session>> train_sessions =
        Select(train, "params.train");
    std::vector<std::shared_ptr<Session>> test_sessions;
    if (test) test_sessions = Select(*test, "params.test");
    Gather(
        std::move(train_sessions), r,
        [this, r, spec, test_sessions, params](std::vector<Trajectory> runs) {
          spec->train = std::move(runs);
          Gather(
              test_sessions, r,
              [this, r, spec, params](std::vector<Trajectory> tests) mutable {
                spec->test = std::move(tests);
                try {
                  json stored;
                  if (store.enabled()) {
                    stored = {{"params", params},
                              {"train", TrajectoriesToJson(spec->train)},
                              {"test", TrajectoriesToJson(spec->test)}};
                  }
                  const std::string id = jobs.Start(std::move(*spec), stored);
                  spdlog::info("job={} started", id);
                  r.Result({{"job", id}});
                } catch (...) {
                  Fail(r, std::current_exception());
                }
              });
        });
  }

  void RecoverJobs(const StoreRecovery& stored, RecoverySummary* summary) {
    jobs.ReserveIds(stored.next_job);
    for (const RecoveredLog& log : stored.jobs) {
      try {
        const json& first = log.records.front();
        if (first.value("op", "") != "spec") {
          throw IoError("the first record is not the job's spec");
        }
        std::shared_ptr<JobSpec> spec =
            JobSpecFromParams(ParseLearnStartParams(first.at("params")));
        spec->train = DatasetFromJson(first.at("train"), log.name + ".train")
                          .trajectories;
        spec->test =
            DatasetFromJson(first.at("test"), log.name + ".test").trajectories;
        const JobState state =
            jobs.Restore(log.name, std::move(*spec), log.records, log.log);
        ++summary->jobs;
        if (state == JobState::kInterrupted) {
          ++summary->interrupted_jobs;
          spdlog::warn("job={} was interrupted; job.resume continues it",
                       log.name);
        }
      } catch (const std::exception& e) {
        const std::string reason = std::string("restore failed: ") + e.what();
        store.Quarantine(LogKind::kJob, log.name, reason);
        summary->quarantined.push_back(log.name + ": " + reason);
      }
    }
  }

  static std::string RequireJobId(const json& params) {
    return ParseJobParams(params).job;
  }

  static RpcError UnknownJob(const std::string& id) {
    return RpcError(RpcErrorCode::kUnknownJob,
                    "no job \"" + id + "\" (job.list shows them)",
                    {{"job", id}});
  }

  void JobGet(const json& params, Responder r) {
    const std::string id = RequireJobId(params);
    std::optional<json> job = jobs.Get(id, true);
    if (!job) throw UnknownJob(id);
    r.Result(std::move(*job));
  }

  void JobWait(const json& params, Responder r) {
    const JobParams p = ParseJobParams(params);
    const std::string& id = p.job;
    double timeout = p.timeout_s;
    if (!(timeout >= 0)) {
      throw InvalidArgumentError("params.timeout_s: must be ≥ 0");
    }
    timeout = std::min(timeout, 3600.0);
    if (!jobs.Get(id, false)) throw UnknownJob(id);
    auto strand = asio::make_strand(compute.get_executor());
    auto timer = std::make_shared<asio::steady_timer>(strand);
    timer->expires_after(std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(timeout)));
    auto answer = [this, id, r]() mutable {
      if (r.answered()) return;
      std::optional<json> job = jobs.Get(id, false);
      if (job) {
        r.Result(std::move(*job));
      } else {
        r.Error(UnknownJob(id));
      }
    };
    timer->async_wait(
        [timer, answer](const boost::system::error_code&) mutable {
          answer();
        });
    jobs.WhenDone(id, [timer, strand, answer]() mutable {
      asio::post(strand, [timer, answer]() mutable {
        answer();
        timer->cancel();
      });
    });
  }

  void JobResume(const json& params, Responder r) {
    const std::string id = RequireJobId(params);
    std::optional<json> job = jobs.Resume(id);
    if (!job) throw UnknownJob(id);
    spdlog::info("job={} resumed", id);
    r.Result(std::move(*job));
  }

  void JobCancel(const json& params, Responder r) {
    const std::string id = RequireJobId(params);
    std::optional<json> job = jobs.Cancel(id);
    if (!job) throw UnknownJob(id);
    spdlog::info("job={} cancel requested", id);
    r.Result(std::move(*job));
  }

  void JobSubscribe(const json& params,
                    const std::shared_ptr<ConnectionState>& connection,
                    Responder r) {
    const std::string id = RequireJobId(params);
    std::weak_ptr<NotificationSink> sink;
    {
      std::lock_guard<std::mutex> lock(mutex);
      auto it = sinks.find(connection->id);
      if (it != sinks.end()) sink = it->second;
    }
    if (!jobs.Get(id, false)) throw UnknownJob(id);
    // Answer first, so that the reply precedes the notifications.
    r.Result({{"subscribed", true}});
    jobs.Subscribe(id, sink);
  }

  void ModelGet(const json& params, Responder r) {
    const ModelGetParams p = ParseModelGetParams(params);
    if (p.job) {
      const std::string& id = *p.job;
      bool known = false;
      std::optional<JobModel> model = jobs.Model(id, &known);
      if (!known) throw UnknownJob(id);
      if (!model) {
        throw RpcError(RpcErrorCode::kJobNotFinished,
                       "job \"" + id + "\" has no result yet (job.wait for it)",
                       {{"job", id}});
      }
      r.Result({{"model", ModelToJson(model->learned)},
                {"covariances", ModelCovariancesToJson(model->learned)},
                {"model_rescaled", ModelToJson(model->rescaled)},
                {"scale", model->scale}});
      return;
    }
    if (!p.session) {
      throw InvalidArgumentError("params: give \"job\" or \"session\"");
    }
    OnSession(*p.session, r, [](Session& s) {
      return json{{"model", ModelToJson(s.model())},
                  {"covariances", ModelCovariancesToJson(s.model())}};
    });
  }

  // Replays one stored session's records on its queue (the update path),
  // decoding each as it comes.
  static void Replay(Session& s, const std::vector<std::string_view>& records) {
    for (std::size_t i = 0; i < records.size(); ++i) {
      if (IsCompactUpdate(records[i])) {
        s.Apply(DecodeCompactUpdate(records[i]));
        continue;
      }
      const json record = DecodeStoredRecord(records[i]);
      const std::string op = record.value("op", "");
      if (op == "create") {
        if (i != 0) throw IoError("a create record after the first");
      } else if (op == "snapshot") {
        if (i != 0) throw IoError("a snapshot record after the first");
        if (record.contains("update")) {
          s.Apply(ParseSessionUpdateParams(record.at("update")));
        }
      } else if (op == "update") {
        s.Apply(ParseSessionUpdateParams(record.at("params")));
      } else {
        throw IoError("record " + std::to_string(i) + ": unknown op \"" + op +
                      "\"");
      }
    }
  }

  // The session of a stored log, before its replay: made from the params
  // of its first record (a create or a snapshot). Throws.
  std::shared_ptr<Session> RestoreSession(const RecoveredSession& log) {
    const json first = DecodeStoredRecord(log.records.front());
    const bool snapshot = first.value("op", "") == "snapshot";
    const json& params = first.at(snapshot ? "create" : "params");
    std::shared_ptr<Session> session =
        registry.Restore(ParseNumberedId(log.name, 's').value(),
                         ParseSessionCreateParams(params), NewQueue());
    session->AttachLog(log.log, params);
    return session;
  }

  void RecoverSessions(StoreRecovery& stored, RecoverySummary* summary) {
    registry.ReserveIds(stored.next_session);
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
      registry.Close(name);
      store.Quarantine(LogKind::kSession, name, reason);
      summary->quarantined.push_back(name + ": " + reason);
    }
    for (const std::shared_ptr<Session>& s : restored) {
      if (registry.Get(s->id()) == s) {
        ++summary->sessions;
        summary->poses += s->poses();
      }
    }
  }

  RecoverySummary Recover() {
    const auto start = Clock::now();
    RecoverySummary summary;
    StoreRecovery stored = store.Recover(FoldStart::kLater);
    spdlog::info("read the data directory in {:.3f} s; replaying",
                 std::chrono::duration<double>(Clock::now() - start).count());
    summary.torn_tails = stored.torn.size();
    summary.migrated = stored.migrated;
    summary.quarantined = stored.quarantined;
    RecoverSessions(stored, &summary);
    RecoverJobs(stored, &summary);
    store.StartFolding();
    summary.seconds =
        std::chrono::duration<double>(Clock::now() - start).count();
    return summary;
  }

  json StoreStats() const {
    if (!store.enabled()) return {{"enabled", false}};
    const auto stats = store.stats();
    json out = {{"enabled", true},
                {"fsync", FsyncPolicyName(store.options().fsync)},
                {"quarantined", store.quarantined()},
                {"commit_rounds", stats.commit_rounds},
                {"commit_syncs", stats.commit_syncs},
                {"commit_acks", stats.commit_acks},
                {"wal_segments", stats.wal.segments},
                {"wal_bytes", stats.wal.bytes},
                {"wal_lsn", stats.wal.written_lsn},
                {"wal_synced_lsn", stats.wal.synced_lsn},
                {"folded_segments", stats.folded_segments}};
    if (store.options().fsync == FsyncPolicy::kInterval) {
      out["fsync_interval_ms"] = store.options().fsync_interval_ms;
    }
    return out;
  }

  json Stats() {
    const JobCounts counts = jobs.Counts();
    const ProcessCpu cpu = ProcessCpuTime();
    std::size_t connections = 0;
    {
      std::lock_guard<std::mutex> lock(mutex);
      connections = sinks.size();
    }
    return {{"uptime_s",
             std::chrono::duration<double>(Clock::now() - started).count()},
            {"connections", connections},
            {"sessions", registry.size()},
            {"jobs",
             {{"queued", counts.queued},
              {"running", counts.running},
              {"interrupted", counts.interrupted},
              {"finished", counts.finished}}},
            {"requests", requests.load()},
            {"errors", errors.load()},
            {"updates", updates.load()},
            {"update_us", latency.Percentiles()},
            {"memory_bytes", registry.memory().total()},
            {"rss_bytes", ResidentBytes()},
            {"cpu_s", {{"user", cpu.user_s}, {"system", cpu.system_s}}},
            {"store", StoreStats()}};
  }
};

Service::Service(const ServiceOptions& options)
    : impl_(std::make_unique<Impl>(options)) {
  if (options.cache_idle_s > 0) {
    // Looked at twice per idle period, so a session waits at most 1.5 of it.
    impl_->cache_sweep = std::make_unique<BackgroundLoop>(
        [impl = impl_.get()] { impl->SweepIdleCaches(); },
        std::chrono::milliseconds(500 * options.cache_idle_s));
  }
}

Service::~Service() { Stop(); }

void Service::BeginDrain() { impl_->jobs.ReleaseWaiters(); }

RecoverySummary Service::Recover() { return impl_->Recover(); }

void Service::Stop() {
  if (impl_->stopped.exchange(true)) return;
  impl_->cache_sweep.reset();  // posts to the pool no more
  impl_->jobs.Shutdown();
  // Pending job.wait timers would hold join() up to their timeout; the
  // transport is drained by now, so what is left has nobody to answer.
  impl_->compute.stop();
  impl_->compute.join();
  impl_->store.Stop();
}

void Service::AttachConnection(std::uint64_t id,
                               std::weak_ptr<NotificationSink> sink) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->sinks[id] = std::move(sink);
}

void Service::DetachConnection(std::uint64_t id) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->sinks.erase(id);
}

void Service::SetShutdownHandler(std::function<void()> handler) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->shutdown = std::move(handler);
}

void Service::Register(Dispatcher& dispatcher) {
  Impl* impl = impl_.get();
  using Connection = std::shared_ptr<ConnectionState>;
  // Counts the request and the errors thrown before it was handed on.
  auto add = [&dispatcher, impl](const char* method, auto body,
                                 bool public_method = false) {
    dispatcher.Register(
        method,
        [impl, body](const json& params, const Connection& connection,
                     Responder r) {
          ++impl->requests;
          try {
            body(params, connection, r);
          } catch (...) {
            ++impl->errors;
            throw;
          }
        },
        public_method);
  };
  add(
      "hello",
      [impl](const json& p, const Connection& c, Responder r) {
        r.Result(impl->Hello(p, *c));
      },
      true);
  add("session.create", [impl](const json& p, const Connection&, Responder r) {
    impl->SessionCreate(p, r);
  });
  add("session.update", [impl](const json& p, const Connection&, Responder r) {
    impl->SessionUpdate(p, r);
  });
  // session.update frames of the common shape skip the DOM.
  dispatcher.SetFastPath([impl, &dispatcher](
                             std::string_view frame, const Connection&,
                             std::function<void(std::string)>& send) {
    return impl->FastSessionUpdate(frame, dispatcher.options().max_depth, send);
  });
  add("session.estimate", [impl](const json& p, const Connection&,
                                 Responder r) { impl->SessionEstimate(p, r); });
  add("session.marginal", [impl](const json& p, const Connection&,
                                 Responder r) { impl->SessionMarginal(p, r); });
  add("session.info", [impl](const json& p, const Connection&, Responder r) {
    impl->SessionInfo(p, r);
  });
  add("session.list", [impl](const json& p, const Connection&, Responder r) {
    impl->SessionList(p, r);
  });
  add("session.set_model",
      [impl](const json& p, const Connection&, Responder r) {
        impl->SessionSetModel(p, r);
      });
  add("session.close", [impl](const json& p, const Connection&, Responder r) {
    impl->SessionClose(p, r);
  });
  add("learn.gradient", [impl](const json& p, const Connection&, Responder r) {
    impl->LearnGradient(p, r);
  });
  add("learn.start", [impl](const json& p, const Connection&, Responder r) {
    impl->LearnStart(p, r);
  });
  add("job.get", [impl](const json& p, const Connection&, Responder r) {
    impl->JobGet(p, r);
  });
  add("job.wait", [impl](const json& p, const Connection&, Responder r) {
    impl->JobWait(p, r);
  });
  add("job.resume", [impl](const json& p, const Connection&, Responder r) {
    impl->JobResume(p, r);
  });
  add("job.cancel", [impl](const json& p, const Connection&, Responder r) {
    impl->JobCancel(p, r);
  });
  add("job.list", [impl](const json& p, const Connection&, Responder r) {
    ParseEmptyParams(p);
    r.Result(impl->jobs.List());
  });
  add("job.subscribe", [impl](const json& p, const Connection& c, Responder r) {
    impl->JobSubscribe(p, c, r);
  });
  add("model.get", [impl](const json& p, const Connection&, Responder r) {
    impl->ModelGet(p, r);
  });
  add("server.stats", [impl](const json& p, const Connection&, Responder r) {
    ParseEmptyParams(p);
    r.Result(impl->Stats());
  });
  add("server.shutdown",
      [impl](const json& p, const Connection& c, Responder r) {
        ParseEmptyParams(p);
        spdlog::info("peer={} conn={} server.shutdown", c->peer, c->id);
        r.Result({{"shutting_down", true}});
        std::function<void()> shutdown;
        {
          std::lock_guard<std::mutex> lock(impl->mutex);
          shutdown = impl->shutdown;
        }
        if (shutdown) shutdown();
      });
}

}  // namespace sigmad::server
