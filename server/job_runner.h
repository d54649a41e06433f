// Training jobs (learn.start) on a job pool of their own threads, separate
// from the compute pool that serves session updates, so that a long job never
// stalls streaming. A job owns copies of its sessions' streams; it outlives
// the connection that started it; cancellation is cooperative (checked
// between iterations); progress is recorded (polling is the source of truth)
// and sent as notifications to the subscribers that are still connected.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "sigmad/data/trajectory.h"
#include "sigmad/data/trajectory_metrics.h"
#include "sigmad/graph/observation_model.h"
#include "sigmad/learn/trainer.h"
#include "sigmad/util/thread_pool.h"
#include "store.h"

namespace sigmad::server {

// Where notifications for one connection go; held weakly by subscriptions,
// so a closed connection is dropped.
class NotificationSink {
 public:
  virtual ~NotificationSink() = default;
  // One complete JSON line without the newline.
  virtual void SendLine(std::string line) = 0;
};

struct JobSpec {
  TrainerOptions options;
  std::vector<Trajectory> train;
  std::vector<Trajectory> test;
  std::optional<ObservationModel> init;    // all ones if not given
  std::optional<ObservationModel> oracle;  // for the "oracle" method
};

// kInterrupted: the daemon stopped (or crashed) while the job was queued or
// running; job.resume continues it from its last checkpoint.
enum class JobState {
  kQueued,
  kRunning,
  kSucceeded,
  kFailed,
  kCancelled,
  kInterrupted
};
const char* JobStateName(JobState state);

struct JobCounts {
  std::size_t queued = 0;
  std::size_t running = 0;
  std::size_t finished = 0;
  std::size_t interrupted = 0;
};

struct JobModel {
  ObservationModel learned;
  ObservationModel rescaled;
  double scale = 1.0;
};

class JobRunner {
 public:
  // `threads` job threads (at least 1). With a `store` (not owned, may be
  // null), each job has a log there: its spec, a checkpoint per iteration,
  // its result.
  explicit JobRunner(int threads, Store* store = nullptr);
  ~JobRunner();
  JobRunner(const JobRunner&) = delete;
  JobRunner& operator=(const JobRunner&) = delete;

  // Validates the spec (InvalidArgumentError) and queues the job: "j-1", ...
  // `stored` is what the log's first record holds besides "op" and "id"
  // (what it takes to rebuild the spec). Throws IoError when the log cannot
  // be created (no job is started then).
  std::string Start(JobSpec spec, const nlohmann::json& stored = {});
  // A job back from the store: `records` are its log's (the spec record
  // first), `spec` rebuilt from it. Finished jobs come back with their
  // result; the others as interrupted. Returns the state.
  JobState Restore(const std::string& id, JobSpec spec,
                   const std::vector<nlohmann::json>& records,
                   std::shared_ptr<DurableLog> log);
  // Ids handed out from now on are at least "j-<next>".
  void ReserveIds(std::uint64_t next);
  // Queues an interrupted job again, from the θ of its last checkpoint
  // (the optimizer's own state, e.g. Adam's moments, starts afresh). The Job
  // after the request; nullopt if unknown; InvalidArgumentError when the job
  // is not interrupted.
  std::optional<nlohmann::json> Resume(const std::string& id);
  // Runs other work (learn.gradient) on the job pool; `pool` is the
  // worker's own engine thread pool.
  void Post(std::function<void(ThreadPool& pool)> task);

  // The Job object of the protocol; nullopt for an unknown id.
  std::optional<nlohmann::json> Get(const std::string& id,
                                    bool with_history) const;
  nlohmann::json List() const;
  // Requests cancellation; the Job after the request, nullopt if unknown.
  std::optional<nlohmann::json> Cancel(const std::string& id);
  // False for an unknown id. A finished job's job.done is sent at once.
  bool Subscribe(const std::string& id, std::weak_ptr<NotificationSink> sink);
  // Calls `done` once when the job has ended (at once, on this thread, if
  // it has). False for an unknown id.
  bool WhenDone(const std::string& id, std::function<void()> done);
  // nullopt with *known false for an unknown id, with *known true for a job
  // without a result.
  std::optional<JobModel> Model(const std::string& id, bool* known) const;
  JobCounts Counts() const;
  // Calls every pending WhenDone callback now, whether or not its job has
  // ended, and every later one at once (the daemon is shutting down: a
  // job.wait is answered with the job as it is rather than never).
  void ReleaseWaiters();
  // Cancels every job and joins the threads.
  void Shutdown();

 private:
  struct Job;
  void WorkerLoop(int worker);
  void Run(const std::shared_ptr<Job>& job, ThreadPool& pool);
  // Trains the running job and records how it ended. Throws
  // CancelledError, or what the trainer throws.
  void Train(Job& job, ThreadPool& pool);
  // One iteration done: journalled, recorded, sent to the subscribers.
  // Whether to go on.
  bool Checkpoint(Job& job, const IterationRecord& record, bool heading);
  void Finish(const std::shared_ptr<Job>& job);
  // Appends to the job's log, if it has one (a failure is logged: the job
  // goes on).
  void Journal(Job& job, const nlohmann::json& record);
  std::shared_ptr<Job> Find(const std::string& id) const;
  nlohmann::json ToJson(const Job& job, bool with_history) const;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void(ThreadPool&)>> tasks_;
  std::map<std::uint64_t, std::shared_ptr<Job>> jobs_;
  std::uint64_t next_id_ = 1;
  Store* store_;
  bool stop_ = false;
  bool released_ = false;  // ReleaseWaiters ran: waits are answered at once
  std::vector<std::thread> threads_;
};

}  // namespace sigmad::server
