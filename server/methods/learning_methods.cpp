#include "methods/learning_methods.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <optional>

#include "feature_check.h"
#include "methods/job_spec.h"
#include "methods/session_replay.h"
#include "sigmad/error.h"
#include "sigmad/learn/gradient.h"
#include "sigmad/learn/model_parameters.h"
#include "sigmad/learn/tracking_loss.h"
#include "sigmad/proto/messages.h"
#include "sigmad/proto/model_json.h"

namespace sigmad::server {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

// learn.gradient's result on `runs` (on a job thread, `pool` its engine
// pool). Throws InvalidArgumentError for runs or a model it cannot use.
json GradientReply(const std::vector<Trajectory>& runs,
                   const ObservationModel& model,
                   const GradientOptions& options, LossMode loss, double lambda,
                   ThreadPool& pool) {
  for (const Trajectory& t : runs) {
    if (!t.has_ground_truth()) {
      throw InvalidArgumentError("params.train: session " + t.name +
                                 " lacks ground truth for some pose (send "
                                 "\"gt\" with every pose)");
    }
  }
  LearningProblem problem(runs, ModelParameters::ForTrajectories(runs, model));
  problem.loss = loss;
  problem.lambda = lambda;
  Eigen::VectorXd theta;
  try {
    theta = problem.parameters.ToVector(model);
  } catch (const Error& e) {
    throw InvalidArgumentError(std::string("params.model: ") + e.what());
  }
  CheckFeaturesCarried(runs, model, problem.parameters, "params.model",
                       "params.model");
  LearningWorkspace workspace(problem.smoother, pool.workers());
  const GradientResult g =
      ComputeGradient(problem, theta, options, pool, workspace);
  json names = json::array();
  json gradient = json::array();
  for (int k = 0; k < problem.parameters.size(); ++k) {
    names.push_back(problem.parameters.Name(k));
    gradient.push_back(g.gradient[k]);
  }
  return {{"loss", g.loss},
          {"parameters", std::move(names)},
          {"gradient", std::move(gradient)},
          {"train", ErrorsToJson(g.smoothed, GroundTruthHeadingsKnown(runs))}};
}

std::string RequireJobId(const json& params) {
  return ParseJobParams(params).job;
}

RpcError UnknownJob(const std::string& id) {
  return RpcError(RpcErrorCode::kUnknownJob,
                  "no job \"" + id + "\" (job.list shows them)", {{"job", id}});
}

}  // namespace

// ------------------------------------------------------------ the streams

std::vector<std::shared_ptr<Session>> LearningMethods::Select(
    const Selection& selection, const std::string& path) {
  std::vector<std::shared_ptr<Session>> out;
  if (selection.tag) {
    out = state_.registry.List(selection.tag);
    if (out.empty()) {
      throw InvalidArgumentError(path + ".tag: no open session has tag \"" +
                                 *selection.tag + "\"");
    }
  } else {
    for (const std::string& id : selection.sessions) {
      out.push_back(state_.RequireSession(id));
    }
  }
  for (const std::shared_ptr<Session>& s : out) {
    if (s->fixed_lag() && !state_.store.enabled()) {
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

void LearningMethods::Gather(
    std::vector<std::shared_ptr<Session>> sessions, Responder r,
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
        state->out[i] = session->fixed_lag()
                            ? StoredStream(state_.store, *session)
                            : session->stream();
        state->out[i].name = session->id();
      } catch (...) {
        std::lock_guard<std::mutex> lock(state->mutex);
        if (!state->error) state->error = std::current_exception();
      }
      if (--state->remaining != 0) return;
      if (state->error) {
        state_.Fail(r, state->error);
      } else {
        state->done(std::move(state->out));
      }
    });
  }
}

// ------------------------------------------------------------ learn.*

void LearningMethods::LearnGradient(const json& params, Responder r) {
  LearnGradientParams p = ParseLearnGradientParams(params);
  const Selection& train = p.train;
  auto model = std::make_shared<ObservationModel>(std::move(p.model));
  GradientOptions options;
  options.method = p.method;
  const LossMode loss = p.loss;
  const double lambda = p.lambda;
  std::vector<std::shared_ptr<Session>> sessions =
      Select(train, "params.train");
  Gather(std::move(sessions), r,
         [this, r, model, options, loss,
          lambda](std::vector<Trajectory> runs) mutable {
           auto shared =
               std::make_shared<std::vector<Trajectory>>(std::move(runs));
           try {
             state_.jobs.Post([this, r, model, options, loss, lambda,
                               shared](ThreadPool& pool) mutable {
               try {
                 r.Result(GradientReply(*shared, *model, options, loss, lambda,
                                        pool));
               } catch (...) {
                 state_.Fail(r, std::current_exception());
               }
             });
           } catch (...) {
             state_.Fail(r, std::current_exception());
           }
         });
}

void LearningMethods::LearnStart(const json& params, Responder r) {
  LearnStartParams p = ParseLearnStartParams(params);
  const Selection train = p.train;
  const std::optional<Selection> test = p.test;
  std::shared_ptr<JobSpec> spec = JobSpecFromParams(std::move(p));
  std::vector<std::shared_ptr<Session>> train_sessions =
      Select(train, "params.train");
  std::vector<std::shared_ptr<Session>> test_sessions;
  if (test) test_sessions = Select(*test, "params.test");
  Gather(std::move(train_sessions), r,
         [this, r, spec, test_sessions, params](std::vector<Trajectory> runs) {
           spec->train = std::move(runs);
           Gather(
               test_sessions, r,
               [this, r, spec, params](std::vector<Trajectory> tests) mutable {
                 spec->test = std::move(tests);
                 try {
                   json stored;
                   if (state_.store.enabled()) {
                     stored = StoredJobSpec(params, *spec);
                   }
                   const std::string id =
                       state_.jobs.Start(std::move(*spec), stored);
                   spdlog::info("job={} started", id);
                   r.Result({{"job", id}});
                 } catch (...) {
                   state_.Fail(r, std::current_exception());
                 }
               });
         });
}

// ------------------------------------------------------------ job.*

void LearningMethods::JobGet(const json& params, Responder r) {
  const std::string id = RequireJobId(params);
  std::optional<json> job = state_.jobs.Get(id, true);
  if (!job) throw UnknownJob(id);
  r.Result(std::move(*job));
}

void LearningMethods::JobWait(const json& params, Responder r) {
  const JobParams p = ParseJobParams(params);
  const std::string& id = p.job;
  double timeout = p.timeout_s;
  if (!(timeout >= 0)) {
    throw InvalidArgumentError("params.timeout_s: must be ≥ 0");
  }
  timeout = std::min(timeout, 3600.0);
  if (!state_.jobs.Get(id, false)) throw UnknownJob(id);
  auto strand = asio::make_strand(state_.compute.get_executor());
  auto timer = std::make_shared<asio::steady_timer>(strand);
  timer->expires_after(std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(timeout)));
  auto answer = [this, id, r]() mutable {
    if (r.answered()) return;
    std::optional<json> job = state_.jobs.Get(id, false);
    if (job) {
      r.Result(std::move(*job));
    } else {
      r.Error(UnknownJob(id));
    }
  };
  timer->async_wait(
      [timer, answer](const boost::system::error_code&) mutable { answer(); });
  state_.jobs.WhenDone(id, [timer, strand, answer]() mutable {
    asio::post(strand, [timer, answer]() mutable {
      answer();
      timer->cancel();
    });
  });
}

void LearningMethods::JobResume(const json& params, Responder r) {
  const std::string id = RequireJobId(params);
  std::optional<json> job = state_.jobs.Resume(id);
  if (!job) throw UnknownJob(id);
  spdlog::info("job={} resumed", id);
  r.Result(std::move(*job));
}

void LearningMethods::JobCancel(const json& params, Responder r) {
  const std::string id = RequireJobId(params);
  std::optional<json> job = state_.jobs.Cancel(id);
  if (!job) throw UnknownJob(id);
  spdlog::info("job={} cancel requested", id);
  r.Result(std::move(*job));
}

void LearningMethods::JobList(const json& params, Responder r) {
  ParseEmptyParams(params);
  r.Result(state_.jobs.List());
}

void LearningMethods::JobSubscribe(
    const json& params, const std::shared_ptr<ConnectionState>& connection,
    Responder r) {
  const std::string id = RequireJobId(params);
  std::weak_ptr<NotificationSink> sink;
  {
    std::lock_guard<std::mutex> lock(state_.mutex);
    auto it = state_.sinks.find(connection->id);
    if (it != state_.sinks.end()) sink = it->second;
  }
  if (!state_.jobs.Get(id, false)) throw UnknownJob(id);
  // Answer first, so that the reply precedes the notifications.
  r.Result({{"subscribed", true}});
  state_.jobs.Subscribe(id, sink);
}

// ------------------------------------------------------------ model.get

void LearningMethods::ModelGet(const json& params, Responder r) {
  const ModelGetParams p = ParseModelGetParams(params);
  if (p.job) {
    const std::string& id = *p.job;
    bool known = false;
    std::optional<JobModel> model = state_.jobs.Model(id, &known);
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
  state_.OnSession(*p.session, r, [](Session& s) {
    return json{{"model", ModelToJson(s.model())},
                {"covariances", ModelCovariancesToJson(s.model())}};
  });
}

}  // namespace sigmad::server
