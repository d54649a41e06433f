#include "methods/session_methods.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <optional>
#include <vector>

#include "compact_update.h"
#include "session_snapshot.h"
#include "sigmad/error.h"
#include "sigmad/proto/messages.h"
#include "sigmad/proto/model_json.h"
#include "sigmad/proto/update_frame.h"
#include "stored_record.h"
#include "update_result.h"

namespace sigmad::server {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

// An update of at most this many poses and factors runs on the I/O thread
// that read it when its session is idle (~10 µs a pose on a d1 chain).
constexpr std::size_t kInlinePoses = 4;
constexpr std::size_t kInlineFactors = 16;

json EstimateToJson(const std::vector<PoseEstimate>& poses) {
  json out = json::array();
  for (const PoseEstimate& p : poses) {
    out.push_back(
        {{"key", p.key},
         {"pose", p.pose3 ? PoseToJson(*p.pose3) : PoseToJson(p.pose)}});
  }
  return out;
}

// "space" only for an se3 session: an se2 one's replies are as they were
// before sessions had a space.
void AddSpace(const Session& s, json& out) {
  if (s.space() != Space::kSe2) {
    out["space"] = std::string(SpaceName(s.space()));
  }
}

json SessionSummary(const Session& s, std::size_t poses, std::size_t factors) {
  json out = {{"session", s.id()},
              {"name", s.name()},
              {"tags", s.tags()},
              {"poses", poses},
              {"factors", factors}};
  AddSpace(s, out);
  return out;
}

// The space of the session `params` name, to read the rest with (se2 when
// there is no such session: the request then fails as it always has).
Space SpaceOf(const ServiceState& state, const json& params) {
  if (state.registry.se3_sessions() == 0 || !params.is_object()) {
    return Space::kSe2;
  }
  const auto it = params.find("session");
  if (it == params.end() || !it->is_string()) return Space::kSe2;
  const std::shared_ptr<Session> s =
      state.registry.Get(it->get_ref<const std::string&>());
  return s ? s->space() : Space::kSe2;
}

}  // namespace

// ------------------------------------------------------------ the log

template <typename F>
void SessionMethods::OnSessionLogged(const std::string& id, Responder r,
                                     std::string record, bool short_task, F f) {
  std::shared_ptr<Session> session = state_.RequireSession(id);
  auto task = [this, session, r, record = std::move(record),
               f = std::move(f)]() mutable {
    try {
      RequireWritable(*session);
      std::string result = f(*session);
      if (!state_.store.enabled()) {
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
                state_.Fail(r, std::make_exception_ptr(StorageError(failure)));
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
      state_.Fail(r, std::current_exception());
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

void SessionMethods::RequireWritable(const Session& s) const {
  if (!state_.store.enabled()) return;
  state_.RequireCurrent(s);
  if (state_.store.refusing_writes()) {
    throw RpcError(RpcErrorCode::kInternalError,
                   "the store refuses writes since a write or sync of its "
                   "write-ahead log failed (" +
                       state_.store.stats().last_error +
                       "); nothing was applied; it tries a new segment "
                       "every second and takes writes again by itself "
                       "(server.stats store.state)",
                   {{"session", s.id()}});
  }
  if (s.log() == nullptr || s.log()->broken()) {
    throw RpcError(RpcErrorCode::kInternalError,
                   "session " + s.id() + " cannot store changes now",
                   {{"session", s.id()}});
  }
}

bool SessionMethods::CompactionDue(const Session& s) const {
  return !s.fixed_lag() &&
         s.log()->records() > state_.options.store.compact_records;
}

void SessionMethods::MaybeCompact(Session& s) {
  if (!CompactionDue(s)) return;
  const auto start = Clock::now();
  try {
    s.log()->Rewrite(SessionSnapshot(s, s.create_params()).dump());
  } catch (const std::exception& e) {
    spdlog::error("session={} compaction failed: {}", s.id(), e.what());
    return;
  }
  spdlog::info(
      "session={} compacted to a snapshot of {} poses in {:.1f} ms", s.id(),
      s.poses(),
      std::chrono::duration<double, std::milli>(Clock::now() - start).count());
}

// ------------------------------------------------------------ session.create

void SessionMethods::Create(const json& params, Responder r) {
  SessionCreateParams input = ParseSessionCreateParams(params);
  std::shared_ptr<Session> session;
  try {
    session = state_.registry.Create(std::move(input), state_.NewQueue());
  } catch (const LimitError& e) {
    throw RpcError(RpcErrorCode::kLimitExceeded, e.what(), e.data());
  }
  spdlog::info("session={} created name={}", session->id(), session->name());
  json result = {{"session", session->id()}, {"name", session->name()}};
  AddSpace(*session, result);
  if (!state_.store.enabled()) {
    r.Result(std::move(result));
    return;
  }
  // The log is created on the session's queue, before any update.
  session->Post([this, session, r, params, result]() mutable {
    try {
      const json record = {
          {"op", "create"}, {"id", session->id()}, {"params", params}};
      std::shared_ptr<DurableLog> log = state_.store.OpenSession(session->id());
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

void SessionMethods::FailCreate(const Session& session, Responder& r,
                                const std::exception& e) {
  state_.registry.Close(session.id());
  state_.Fail(r, std::make_exception_ptr(RpcError(
                     RpcErrorCode::kInternalError,
                     std::string("could not store the session's create "
                                 "record, so no session was created: ") +
                         e.what() +
                         " (check the data directory's free space and "
                         "permissions)")));
}

// ------------------------------------------------------------ session.update

void SessionMethods::Update(const json& params, Responder r) {
  SessionUpdateParams input =
      ParseSessionUpdateParams(params, SpaceOf(state_, params));
  std::string record =
      state_.store.enabled() ? UpdateRecord(input, params) : "";
  ApplyUpdate(std::move(input), std::move(record), std::move(r));
}

bool SessionMethods::FastUpdate(std::string_view frame, int max_depth,
                                std::function<void(std::string)>& send) {
  std::optional<UpdateFrame> parsed = ReadUpdateFrame(frame, max_depth);
  if (!parsed) return false;
  // It reads the se2 forms: an se3 session's update takes the strict path.
  if (state_.registry.se3_sessions() != 0) {
    const std::shared_ptr<Session> s =
        state_.registry.Get(parsed->params.session);
    if (s && s->space() == Space::kSe3) return false;
  }
  std::string record;
  if (state_.store.enabled()) {
    std::optional<std::string> compact = EncodeCompactUpdate(parsed->params);
    // Stored as the JSON text of its params then, which the DOM has.
    if (!compact) return false;
    record = std::move(*compact);
  }
  ++state_.requests;
  Responder r(std::move(parsed->id), false, std::move(send));
  try {
    ApplyUpdate(std::move(parsed->params), std::move(record), r);
  } catch (...) {
    state_.Fail(r, std::current_exception());
  }
  return true;
}

void SessionMethods::ApplyUpdate(SessionUpdateParams input, std::string record,
                                 Responder r) {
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
        state_.updates += static_cast<std::uint64_t>(outcome.updates);
        if (outcome.updates > 0) state_.latency.Add(us / outcome.updates);
        spdlog::debug("session={} update poses={} us={:.0f}", s.id(),
                      outcome.poses, us);
        return UpdateResultText(outcome, us);
      });
}

// ------------------------------------------------------------ the readers

void SessionMethods::Estimate(const json& params, Responder r) {
  SessionEstimateParams p = ParseSessionEstimateParams(params);
  state_.OnSession(p.session, r, [keys = std::move(p.keys)](Session& s) {
    return json{{"poses", EstimateToJson(s.Estimate(keys ? &*keys : nullptr))}};
  });
}

void SessionMethods::Marginal(const json& params, Responder r) {
  SessionMarginalParams p = ParseSessionMarginalParams(params);
  if (p.keys) {
    state_.OnSession(p.session, r, [keys = std::move(*p.keys)](Session& s) {
      const std::vector<Eigen::MatrixXd> covariances = s.Marginals(keys);
      json marginals = json::array();
      for (std::size_t i = 0; i < keys.size(); ++i) {
        marginals.push_back(
            {{"key", keys[i]}, {"covariance", MatrixToJson(covariances[i])}});
      }
      return json{{"marginals", std::move(marginals)}};
    });
    return;
  }
  const Key key = p.key;
  state_.OnSession(p.session, r, [key](Session& s) {
    return json{{"key", key}, {"covariance", MatrixToJson(s.Marginal(key))}};
  });
}

void SessionMethods::Info(const json& params, Responder r) {
  state_.OnSession(ParseSessionParams(params).session, r, [](Session& s) {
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
    AddSpace(s, out);
    return out;
  });
}

void SessionMethods::List(const json& params, Responder r) {
  const std::optional<std::string> tag = ParseSessionListParams(params).tag;
  std::vector<std::shared_ptr<Session>> sessions = state_.registry.List(tag);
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
    if (s->log() != nullptr && s->log()->stale()) {
      // Counted as stored, not with the change the store refused.
      try {
        s = state_.Reload(s);
      } catch (const std::exception& e) {
        spdlog::error("session={}: {}", s->id(), e.what());
      }
    }
    s->Post([state, s, i] {
      state->rows[i] = SessionSummary(*s, s->poses(), s->factors());
      if (--state->remaining == 0) {
        state->r.Result({{"sessions", std::move(state->rows)}});
      }
    });
  }
}

// ------------------------------------------------------------ the writers

void SessionMethods::SetModel(const json& params, Responder r) {
  SessionSetModelParams p =
      ParseSessionSetModelParams(params, SpaceOf(state_, params));
  auto model = std::make_shared<ObservationModel>(std::move(p.model));
  const std::string id = p.session;
  state_.OnSession(id, r, [this, model](Session& s) {
    RequireWritable(s);
    try {
      s.SetModel(*model);
    } catch (const IndeterminateSystemError& e) {
      throw RpcError(RpcErrorCode::kIndeterminate,
                     std::string(e.what()) + " (the session is unchanged)",
                     {{"key", e.key()}, {"session", s.id()}});
    }
    // The history before the new model is replaced by a snapshot.
    if (state_.store.enabled()) {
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

void SessionMethods::Close(const json& params, Responder r) {
  const std::string id = ParseSessionParams(params).session;
  std::shared_ptr<Session> session = state_.RequireSession(id);
  if (!state_.registry.Close(id))
    state_.RequireSession(id);  // closed meanwhile
  spdlog::info("session={} closed", id);
  // After the updates queued before it, the session gives its memory
  // back and its log becomes a tombstone.
  session->Post([this, session, r]() mutable {
    session->ReleaseMemory();
    try {
      if (state_.store.enabled() && session->log() != nullptr) {
        session->log()->Rewrite(
            json{{"op", "closed"}, {"id", session->id()}}.dump());
      }
      r.Result({{"closed", true}});
    } catch (const std::exception& e) {
      state_.Fail(r, std::make_exception_ptr(RpcError(
                         RpcErrorCode::kInternalError,
                         "session " + session->id() +
                             " is closed, but its log could not be marked so "
                             "and it will come back after a restart: " +
                             e.what())));
    }
  });
}

}  // namespace sigmad::server
