#include "job_runner.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <utility>

#include "feature_check.h"
#include "numbered_id.h"
#include "sigmad/error.h"
#include "sigmad/graph/feature.h"
#include "sigmad/learn/model_parameters.h"
#include "sigmad/learn/tracking_loss.h"
#include "sigmad/proto/messages.h"

namespace sigmad::server {

using nlohmann::json;

struct JobRunner::Job {
  std::string id;
  JobSpec spec;
  ModelParameters parameters;
  ObservationModel init;
  std::atomic<bool> cancel{false};
  std::atomic<bool> user_cancelled{false};  // by job.cancel, not a shutdown
  std::shared_ptr<DurableLog> log;
  int offset = 0;  // iterations done before a resume
  // θ at the start of the last recorded iteration: where a resume begins.
  std::optional<Eigen::VectorXd> checkpoint_theta;
  // Guarded by the runner's mutex from here on.
  JobState state = JobState::kQueued;
  int iteration = 0;
  std::optional<double> loss;
  std::string error;
  json history = json::array();
  std::optional<json> result;
  std::optional<JobModel> model;
  std::vector<std::weak_ptr<NotificationSink>> subscribers;
  std::vector<std::function<void()>> waiters;

  Job(std::string job_id, JobSpec job_spec, ModelParameters params)
      : id(std::move(job_id)),
        spec(std::move(job_spec)),
        parameters(std::move(params)) {}
  bool finished() const {
    return state != JobState::kQueued && state != JobState::kRunning;
  }
};

namespace {

std::string NotificationLine(const char* method, json params) {
  json message = {
      {"jsonrpc", "2.0"}, {"method", method}, {"params", std::move(params)}};
  return message.dump(-1, ' ', false, json::error_handler_t::replace);
}

void SendAll(const std::vector<std::weak_ptr<NotificationSink>>& sinks,
             const std::string& line) {
  for (const auto& weak : sinks) {
    if (auto sink = weak.lock()) sink->SendLine(line);
  }
}

// Keeps the history entries of the first `from` iterations (1-based).
void DropHistoryFrom(json& history, int from) {
  json kept = json::array();
  for (json& entry : history) {
    if (entry.at("iteration").get<int>() <= from) {
      kept.push_back(std::move(entry));
    }
  }
  history = std::move(kept);
}

// A finished training's result: the learned model and its errors on the
// training runs, and on the test runs when there are some. `offset`: the
// iterations done before a resume.
json TrainingResult(const JobSpec& spec, int offset,
                    const TrainerSummary& summary, bool heading,
                    ThreadPool& pool) {
  const ModelEvaluation train_eval =
      EvaluateModel(spec.train, summary.learned, spec.options.smoother, pool);
  json result = {{"model", ModelToJson(summary.learned)},
                 {"model_rescaled", ModelToJson(summary.rescaled)},
                 {"scale", summary.scale},
                 {"iterations", offset + summary.iterations},
                 {"time_per_iteration_s", summary.median_iteration_s},
                 {"total_s", summary.total_s},
                 {"termination", summary.termination},
                 {"train", ErrorsToJson(train_eval.smoothed, heading)}};
  if (!spec.test.empty()) {
    const ModelEvaluation test_eval =
        EvaluateModel(spec.test, summary.learned, spec.options.smoother, pool);
    result["test"] =
        ErrorsToJson(test_eval.smoothed, GroundTruthHeadingsKnown(spec.test));
  }
  return result;
}

}  // namespace

const char* JobStateName(JobState state) {
  switch (state) {
    case JobState::kQueued:
      return "queued";
    case JobState::kRunning:
      return "running";
    case JobState::kSucceeded:
      return "succeeded";
    case JobState::kFailed:
      return "failed";
    case JobState::kCancelled:
      return "cancelled";
    case JobState::kInterrupted:
      return "interrupted";
  }
  return "unknown";
}

static std::optional<JobState> JobStateFromName(const std::string& name) {
  for (JobState state :
       {JobState::kQueued, JobState::kRunning, JobState::kSucceeded,
        JobState::kFailed, JobState::kCancelled, JobState::kInterrupted}) {
    if (name == JobStateName(state)) return state;
  }
  return std::nullopt;
}

// The model training starts from: the spec's (with the sigmas of every
// type in the training set, and whatever bias, scale or kernel it
// declares), else all sigmas one.
static ObservationModel InitialModel(const JobSpec& spec) {
  const ModelParameters sigmas = ModelParameters::ForTrajectories(spec.train);
  if (!spec.init) return sigmas.ToModel(Eigen::VectorXd::Ones(sigmas.size()));
  try {
    sigmas.ToVector(*spec.init);
  } catch (const Error& e) {
    throw InvalidArgumentError(std::string("params.init: ") + e.what());
  }
  return *spec.init;
}

// θ of a job, as its trainer will see it: the entries it names, else the
// default over its initial model. Throws InvalidArgumentError naming a bad
// entry as params.learn.
static ModelParameters JobParameters(const JobSpec& spec,
                                     const ObservationModel& init) {
  for (const std::string& name : spec.options.learn) {
    const std::size_t at = name.find('@');
    if (at == std::string::npos) continue;
    try {
      Feature::Parse(name.substr(at + 1));
    } catch (const InvalidArgumentError& e) {
      throw InvalidArgumentError("params.learn: " + name + ": " + e.what());
    }
  }
  try {
    return ModelParameters::ForLearning(spec.options.learn, spec.train, init);
  } catch (const InvalidArgumentError& e) {
    throw InvalidArgumentError(std::string("params.") + e.what());
  }
}

JobRunner::JobRunner(int threads, Store* store) : store_(store) {
  for (int i = 0; i < std::max(1, threads); ++i) {
    threads_.emplace_back([this, i] { WorkerLoop(i); });
  }
}

JobRunner::~JobRunner() { Shutdown(); }

void JobRunner::ReleaseWaiters() {
  std::vector<std::function<void()>> waiters;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    released_ = true;  // and a wait that comes later is answered at once
    for (auto& [number, job] : jobs_) {
      for (auto& waiter : job->waiters) waiters.push_back(std::move(waiter));
      job->waiters.clear();
    }
  }
  for (auto& waiter : waiters) waiter();
}

void JobRunner::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stop_ && threads_.empty()) return;
    stop_ = true;
    for (auto& [number, job] : jobs_) job->cancel = true;
  }
  wake_.notify_all();
  for (std::thread& thread : threads_) {
    if (thread.joinable()) thread.join();
  }
  threads_.clear();
}

void JobRunner::WorkerLoop(int /*worker*/) {
  ThreadPool pool(1);  // the job thread itself runs the replays
  for (;;) {
    std::function<void(ThreadPool&)> task;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stop_ || !tasks_.empty(); });
      if (tasks_.empty()) return;
      task = std::move(tasks_.front());
      tasks_.pop_front();
    }
    task(pool);
  }
}

void JobRunner::Post(std::function<void(ThreadPool&)> task) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stop_) throw CancelledError("the server is shutting down");
    tasks_.push_back(std::move(task));
  }
  wake_.notify_one();
}

std::string JobRunner::Start(JobSpec spec, const json& stored) {
  if (std::string problem = spec.options.Validate(); !problem.empty()) {
    throw InvalidArgumentError("params: " + problem);
  }
  if (spec.train.empty()) {
    throw InvalidArgumentError("params.train: no sessions selected");
  }
  for (const Trajectory& t : spec.train) {
    if (!t.has_ground_truth()) {
      throw InvalidArgumentError("params.train: session \"" + t.name +
                                 "\" lacks ground truth for some pose "
                                 "(send \"gt\" with every pose)");
    }
  }
  for (const Trajectory& t : spec.test) {
    if (!t.has_ground_truth()) {
      throw InvalidArgumentError("params.test: session \"" + t.name +
                                 "\" lacks ground truth for some pose");
    }
  }
  if (spec.options.method == LearnMethod::kOracle && !spec.oracle) {
    throw InvalidArgumentError(
        "params.oracle: the oracle method needs the generating model");
  }
  ObservationModel init = InitialModel(spec);
  ModelParameters parameters = JobParameters(spec, init);
  for (const std::vector<Trajectory>* runs : {&spec.train, &spec.test}) {
    CheckFeaturesCarried(*runs, init, parameters, "params.init",
                         "params.learn");
    if (spec.oracle) {
      CheckFeaturesCarried(*runs, *spec.oracle, parameters, "params.oracle",
                           "params.learn");
    }
  }
  std::uint64_t number = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stop_) throw CancelledError("the server is shutting down");
    number = next_id_++;
  }
  auto job = std::make_shared<Job>("j-" + std::to_string(number),
                                   std::move(spec), std::move(parameters));
  job->init = std::move(init);
  if (store_ != nullptr && store_->enabled()) {
    json record = stored.is_object() ? stored : json::object();
    record["op"] = "spec";
    record["id"] = job->id;
    job->log = store_->CreateJobLog(job->id, record.dump());
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stop_) throw CancelledError("the server is shutting down");
    jobs_.emplace(number, job);
    tasks_.push_back([this, job](ThreadPool& pool) { Run(job, pool); });
  }
  wake_.notify_one();
  return job->id;
}

JobState JobRunner::Restore(const std::string& id, JobSpec spec,
                            const std::vector<json>& records,
                            std::shared_ptr<DurableLog> log) {
  const std::optional<std::uint64_t> number = ParseNumberedId(id, 'j');
  if (!number) throw InvalidArgumentError("not a job id: " + id);
  ObservationModel init = InitialModel(spec);
  ModelParameters parameters = JobParameters(spec, init);
  auto job = std::make_shared<Job>(id, std::move(spec), parameters);
  job->init = std::move(init);
  job->log = std::move(log);
  bool finished = false;
  for (std::size_t i = 1; i < records.size(); ++i) {
    const json& record = records[i];
    const std::string op = record.value("op", "");
    if (op == "checkpoint") {
      job->iteration = record.at("iteration").get<int>();
      job->loss = record.at("loss").get<double>();
      job->history.push_back(record.at("entry"));
      Eigen::VectorXd theta(static_cast<int>(record.at("theta").size()));
      for (int k = 0; k < theta.size(); ++k) {
        theta[k] = record.at("theta")[k].get<double>();
      }
      job->checkpoint_theta = std::move(theta);
    } else if (op == "resume") {
      const int from = record.at("from").get<int>();
      DropHistoryFrom(job->history, from);
    } else if (op == "result") {
      const std::optional<JobState> state =
          JobStateFromName(record.at("state").get<std::string>());
      if (!state) throw InvalidArgumentError("unknown job state in " + id);
      job->state = *state;
      job->iteration = record.at("iteration").get<int>();
      if (record.at("loss").is_number()) {
        job->loss = record.at("loss").get<double>();
      }
      job->error = record.value("error", "");
      if (record.at("result").is_object()) {
        const json& result = record.at("result");
        job->result = result;
        job->model = JobModel{
            ParseModel(result.at("model"), "result.model"),
            ParseModel(result.at("model_rescaled"), "result.model_rescaled"),
            result.at("scale").get<double>()};
      }
      finished = true;
    } else {
      throw InvalidArgumentError("record " + std::to_string(i) + " of " + id +
                                 ": unknown op \"" + op + "\"");
    }
  }
  if (finished) {
    job->spec.train = {};
    job->spec.test = {};
  } else {
    job->state = JobState::kInterrupted;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  jobs_[*number] = job;
  next_id_ = std::max(next_id_, *number + 1);
  return job->state;
}

void JobRunner::ReserveIds(std::uint64_t next) {
  std::lock_guard<std::mutex> lock(mutex_);
  next_id_ = std::max(next_id_, next);
}

std::optional<json> JobRunner::Resume(const std::string& id) {
  std::shared_ptr<Job> job;
  json out;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job = Find(id);
    if (!job) return std::nullopt;
    if (job->state != JobState::kInterrupted) {
      throw InvalidArgumentError("params.job: " + id + " is " +
                                 JobStateName(job->state) +
                                 "; only an interrupted job can be resumed");
    }
    if (stop_) throw CancelledError("the server is shutting down");
    // The last recorded iteration runs again, from its θ.
    const int from = job->history.empty() ? 0 : job->iteration - 1;
    DropHistoryFrom(job->history, from);
    if (job->checkpoint_theta) {
      job->init = job->parameters.ToModel(*job->checkpoint_theta);
    }
    job->offset = from;
    job->iteration = from;
    job->cancel = false;
    job->user_cancelled = false;
    job->state = JobState::kQueued;
    tasks_.push_back([this, job](ThreadPool& pool) { Run(job, pool); });
    out = ToJson(*job, false);
  }
  Journal(*job, {{"op", "resume"}, {"from", job->offset}});
  wake_.notify_one();
  return out;
}

void JobRunner::Journal(Job& job, const json& record) {
  if (!job.log) return;
  try {
    job.log->Append(record.dump(), [id = job.id](std::exception_ptr e) {
      if (!e) return;
      try {
        std::rethrow_exception(e);
      } catch (const std::exception& failure) {
        spdlog::error("job={} could not sync its log: {}", id, failure.what());
      }
    });
  } catch (const std::exception& e) {
    spdlog::error("job={} could not write its log: {}", job.id, e.what());
  }
}

void JobRunner::Run(const std::shared_ptr<Job>& job, ThreadPool& pool) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (job->finished()) return;
    if (job->cancel) {
      job->state =
          job->user_cancelled ? JobState::kCancelled : JobState::kInterrupted;
    } else {
      job->state = JobState::kRunning;
    }
  }
  if (job->state != JobState::kRunning) {
    Finish(job);
    return;
  }
  try {
    Train(*job, pool);
  } catch (const CancelledError&) {
    std::lock_guard<std::mutex> lock(mutex_);
    job->state =
        job->user_cancelled ? JobState::kCancelled : JobState::kInterrupted;
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    job->state = JobState::kFailed;
    job->error = e.what();
  }
  Finish(job);
}

void JobRunner::Train(Job& job, ThreadPool& pool) {
  const JobSpec& spec = job.spec;
  const bool heading = GroundTruthHeadingsKnown(spec.train);
  TrainerOptions options = spec.options;
  options.iterations = std::max(1, options.iterations - job.offset);
  Trainer trainer(options, pool);
  const TrainerSummary summary = trainer.Train(
      spec.train, job.init, spec.oracle ? &*spec.oracle : nullptr,
      [this, &job, heading](const IterationRecord& record) {
        return Checkpoint(job, record, heading);
      },
      &job.cancel);
  json result = TrainingResult(spec, job.offset, summary, heading, pool);
  std::lock_guard<std::mutex> lock(mutex_);
  if ((summary.cancelled || job.cancel) && !job.user_cancelled) {
    // Stopped by a shutdown: resumable, like a crash (iteration stays the
    // last recorded one, as a restart will find it).
    job.state = JobState::kInterrupted;
  } else {
    job.iteration = job.offset + summary.iterations;
    if (job.offset > 0) result["resumed_from"] = job.offset;
    job.result = std::move(result);
    job.model = JobModel{summary.learned, summary.rescaled, summary.scale};
    job.state = summary.cancelled || job.cancel ? JobState::kCancelled
                                                : JobState::kSucceeded;
  }
}

bool JobRunner::Checkpoint(Job& job, const IterationRecord& record,
                           bool heading) {
  // 1-based, counting the iterations before a resume.
  const int iteration = job.offset + record.iteration + 1;
  json theta = json::object();
  for (int k = 0;
       k < job.parameters.size() && k < static_cast<int>(record.theta.size());
       ++k) {
    theta[job.parameters.Name(k)] = record.theta[k];
  }
  json params = {{"job", job.id},
                 {"iteration", iteration},
                 {"iterations", job.spec.options.iterations},
                 {"loss", record.loss},
                 {"train", ErrorsToJson(record.train, heading)},
                 {"theta", theta}};
  json entry = params;
  entry.erase("job");
  entry.erase("iterations");
  entry["elapsed_s"] = record.elapsed_s;
  // Journalled before it is shown: an iteration job.get reports is one a
  // restart finds.
  Journal(job, {{"op", "checkpoint"},
                {"iteration", iteration},
                {"loss", record.loss},
                {"theta", std::vector<double>(
                              record.theta.data(),
                              record.theta.data() + record.theta.size())},
                {"entry", entry}});
  std::vector<std::weak_ptr<NotificationSink>> sinks;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job.iteration = iteration;
    job.loss = record.loss;
    job.checkpoint_theta = record.theta;
    job.history.push_back(std::move(entry));
    sinks = job.subscribers;
  }
  SendAll(sinks, NotificationLine("job.progress", std::move(params)));
  return !job.cancel.load();
}

void JobRunner::Finish(const std::shared_ptr<Job>& job) {
  std::vector<std::weak_ptr<NotificationSink>> sinks;
  std::vector<std::function<void()>> waiters;
  json done;
  json result;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    sinks.swap(job->subscribers);
    waiters.swap(job->waiters);
    done = ToJson(*job, false);
    if (job->state != JobState::kInterrupted) {
      result = {{"op", "result"},
                {"state", JobStateName(job->state)},
                {"iteration", job->iteration},
                {"loss", job->loss ? json(*job->loss) : json(nullptr)},
                {"error", job->error},
                {"result", job->result ? *job->result : json(nullptr)}};
      // The streams are not needed any more (an interrupted job keeps
      // them for job.resume).
      job->spec.train = {};
      job->spec.test = {};
    }
  }
  if (!result.is_null()) Journal(*job, result);
  SendAll(sinks, NotificationLine("job.done", std::move(done)));
  for (auto& waiter : waiters) waiter();
}

std::shared_ptr<JobRunner::Job> JobRunner::Find(const std::string& id) const {
  const std::optional<std::uint64_t> number = ParseNumberedId(id, 'j');
  if (!number) return nullptr;
  auto it = jobs_.find(*number);
  return it == jobs_.end() ? nullptr : it->second;
}

json JobRunner::ToJson(const Job& job, bool with_history) const {
  json out = {{"job", job.id},
              {"state", JobStateName(job.state)},
              {"method", LearnMethodName(job.spec.options.method)},
              {"iteration", job.iteration},
              {"iterations", job.spec.options.iterations},
              {"loss", job.loss ? json(*job.loss) : json(nullptr)}};
  if (!job.error.empty()) out["error"] = job.error;
  if (job.result) out["result"] = *job.result;
  if (with_history) out["history"] = job.history;
  return out;
}

std::optional<json> JobRunner::Get(const std::string& id,
                                   bool with_history) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::shared_ptr<Job> job = Find(id);
  if (!job) return std::nullopt;
  return ToJson(*job, with_history);
}

json JobRunner::List() const {
  std::lock_guard<std::mutex> lock(mutex_);
  json jobs = json::array();
  for (const auto& [number, job] : jobs_) jobs.push_back(ToJson(*job, false));
  return {{"jobs", std::move(jobs)}};
}

std::optional<json> JobRunner::Cancel(const std::string& id) {
  std::shared_ptr<Job> job;
  bool finish_now = false;
  json out;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job = Find(id);
    if (!job) return std::nullopt;
    if (job->finished()) return ToJson(*job, false);
    job->user_cancelled = true;
    job->cancel = true;
    if (job->state == JobState::kQueued) {
      job->state = JobState::kCancelled;
      finish_now = true;
    }
    out = ToJson(*job, false);
  }
  if (finish_now) Finish(job);
  return out;
}

bool JobRunner::Subscribe(const std::string& id,
                          std::weak_ptr<NotificationSink> sink) {
  json done;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    std::shared_ptr<Job> job = Find(id);
    if (!job) return false;
    if (!job->finished()) {
      // Drop the subscriptions of closed connections while here.
      std::erase_if(job->subscribers,
                    [](const auto& weak) { return weak.expired(); });
      job->subscribers.push_back(std::move(sink));
      return true;
    }
    done = ToJson(*job, false);
  }
  SendAll({sink}, NotificationLine("job.done", std::move(done)));
  return true;
}

bool JobRunner::WhenDone(const std::string& id, std::function<void()> done) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    std::shared_ptr<Job> job = Find(id);
    if (!job) return false;
    if (!job->finished() && !released_) {
      job->waiters.push_back(std::move(done));
      return true;
    }
  }
  done();
  return true;
}

std::optional<JobModel> JobRunner::Model(const std::string& id,
                                         bool* known) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::shared_ptr<Job> job = Find(id);
  *known = job != nullptr;
  if (!job) return std::nullopt;
  return job->model;
}

JobCounts JobRunner::Counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  JobCounts counts;
  for (const auto& [number, job] : jobs_) {
    if (job->state == JobState::kQueued) {
      ++counts.queued;
    } else if (job->state == JobState::kRunning) {
      ++counts.running;
    } else if (job->state == JobState::kInterrupted) {
      ++counts.interrupted;
    } else {
      ++counts.finished;
    }
  }
  return counts;
}

}  // namespace sigmad::server
