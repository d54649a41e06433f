#include "cli/load_command.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <thread>
#include <unordered_map>

#include "cli/connection.h"
#include "cli/daemon_process.h"
#include "cli/help_text.h"
#include "cli/load_report.h"
#include "cli/progress_bar.h"
#include "lib/wire.h"
#include "sigmad/data/nav2d.h"
#include "sigmad/error.h"
#include "sigmad/proto/model_json.h"

namespace sigmad::cli {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

// Open loop: requests in flight on one connection beyond which it waits.
constexpr std::size_t kMaxOpenInFlight = 100000;
// After the duration limit, how long answers still in flight are awaited.
constexpr auto kDrainGrace = std::chrono::seconds(2);

struct LoadFlags {
  ConnectionFlags connection;
  std::string sigmad;
  int sessions = 16;
  int steps = 100;
  int connections = 4;
  int pipeline = 1;
  double rate = 0.0;
  bool train_job = false;
  int train_iterations = 5;
  double duration_limit_s = 60.0;
  std::string format = "text";
  bool json = false;  // --json: the same as --format json
  std::uint64_t seed = 1;
  bool keep_sessions = false;
  std::string ack_log;
};

struct Request {
  json params;
  std::size_t factors = 0;
  std::size_t session = 0;  // index
  int step = 0;
};

struct WorkerResult {
  std::vector<double> latencies_ms;
  std::uint64_t requests = 0;
  std::uint64_t factors = 0;
  std::uint64_t errors = 0;
  bool time_limited = false;
  std::string first_error;
  Clock::time_point last_response{};
  // Session index → poses acknowledged (its updates are answered in order).
  std::unordered_map<std::size_t, int> acknowledged;
};

class Worker {
 public:
  Worker(client::Client client, std::vector<Request> requests,
         const LoadFlags& flags, int index, std::atomic<std::uint64_t>& sent)
      : client_(std::move(client)),
        requests_(std::move(requests)),
        flags_(flags),
        index_(index),
        sent_(sent) {}

  WorkerResult Run(Clock::time_point start, Clock::time_point limit) {
    try {
      Loop(start, limit);
    } catch (const std::exception& e) {
      // The connection is gone: what was in flight is lost.
      Error(e.what());
      result_.errors += pending_.size();
      pending_.clear();
    }
    return std::move(result_);
  }

 private:
  Clock::time_point Intended(Clock::time_point start, std::size_t i) const {
    const double seconds =
        (static_cast<double>(i) * flags_.connections + index_) / flags_.rate;
    return start + std::chrono::duration_cast<Clock::duration>(
                       std::chrono::duration<double>(seconds));
  }

  void SendNext(Clock::time_point intended) {
    if (pending_.empty()) last_progress_ = Clock::now();
    Request& r = requests_[next_++];
    const std::uint64_t id =
        client_.Send("session.update", std::move(r.params));
    pending_.emplace(id, InFlight{intended, r.factors, r.session, r.step});
    sent_.fetch_add(1, std::memory_order_relaxed);
  }

  void Error(const std::string& message) {
    ++result_.errors;
    if (result_.first_error.empty()) result_.first_error = message;
  }

  void Record(const client::Response& r) {
    const auto it = pending_.find(r.id);
    if (it == pending_.end()) return;
    const Clock::time_point now = Clock::now();
    result_.last_response = now;
    if (r.error) {
      Error(r.error->what());
    } else {
      const InFlight& sent = it->second;
      ++result_.requests;
      result_.factors += sent.factors;
      result_.latencies_ms.push_back(
          std::chrono::duration<double, std::milli>(now - sent.intended)
              .count());
      int& acknowledged = result_.acknowledged[sent.session];
      acknowledged = std::max(acknowledged, sent.step + 1);
    }
    pending_.erase(it);
  }

  void Loop(Clock::time_point start, Clock::time_point limit) {
    const bool open = flags_.rate > 0;
    const std::size_t window = static_cast<std::size_t>(flags_.pipeline);
    last_progress_ = Clock::now();
    for (;;) {
      const Clock::time_point now = Clock::now();
      const bool stopped = now >= limit;
      if (stopped && next_ < requests_.size()) result_.time_limited = true;
      if (!stopped && next_ < requests_.size()) {
        if (open) {
          const Clock::time_point due = Intended(start, next_);
          if (now >= due && pending_.size() < kMaxOpenInFlight) {
            SendNext(due);
            continue;
          }
        } else if (pending_.size() < window) {
          SendNext(now);
          continue;
        }
      }
      if (pending_.empty()) {
        if (stopped || next_ >= requests_.size()) return;
      }
      Clock::time_point until = last_progress_ + client_.timeout();
      if (stopped) until = std::min(until, limit + kDrainGrace);
      if (open && !stopped && next_ < requests_.size()) {
        until = std::min(until, Intended(start, next_));
      }
      if (pending_.empty()) {
        std::this_thread::sleep_until(std::min(until, limit));
        continue;
      }
      std::optional<client::Response> r =
          client_.ReceiveAnyUntil(std::min(until, limit + kDrainGrace));
      if (r) {
        Record(*r);
        last_progress_ = Clock::now();
        continue;
      }
      const Clock::time_point after = Clock::now();
      if (after >= limit + kDrainGrace) {
        // Unanswered at the end: lost, not late.
        result_.time_limited = true;
        Error(std::to_string(pending_.size()) +
              " requests unanswered at the duration limit");
        result_.errors += pending_.size() - 1;
        pending_.clear();
        return;
      }
      if (after >= last_progress_ + client_.timeout()) {
        throw client::ClientError::Transport(
            "no response within the timeout on connection " +
            std::to_string(index_));
      }
    }
  }

  client::Client client_;
  std::vector<Request> requests_;
  const LoadFlags& flags_;
  int index_;
  std::atomic<std::uint64_t>& sent_;
  std::size_t next_ = 0;
  Clock::time_point last_progress_{};
  struct InFlight {
    Clock::time_point intended;
    std::size_t factors = 0;
    std::size_t session = 0;
    int step = 0;
  };
  std::unordered_map<std::uint64_t, InFlight> pending_;  // by request id
  WorkerResult result_;
};

std::string StartTrainJob(client::Client& control,
                          const std::vector<std::string>& ids,
                          const LoadFlags& flags) {
  const std::size_t n = std::max<std::size_t>(1, ids.size() / 4);
  const json train = {
      {"sessions", std::vector<std::string>(ids.begin(), ids.begin() + n)}};
  return control
      .Call("learn.start", {{"train", train},
                            {"method", "fd"},
                            {"optimizer", "lm"},
                            {"iterations", flags.train_iterations}})
      .at("job")
      .get<std::string>();
}

int RunLoad(const LoadFlags& flags) {
  Nav2dOptions options = Nav2dOptions::Preset("d1");
  options.trajectories = flags.sessions;
  options.steps = flags.steps;
  options.seed = flags.seed;
  const Dataset dataset = GenerateNav2d(options);
  const json model = ObservationModelToJson(dataset.generating_model);

  std::optional<DaemonProcess> daemon;
  ConnectionFlags connection = flags.connection;
  if (!AddressGiven(connection.addr)) {
    daemon.emplace(DaemonProcess::Start(
        flags.sigmad.empty() ? SigmadBesideSelf() : flags.sigmad,
        std::chrono::seconds(15)));
    connection.addr = daemon->address();
  }

  client::Client control = OpenClient(connection);
  std::vector<std::string> ids;
  const std::string tag = "load-" + std::to_string(::getpid());
  for (const Trajectory& t : dataset.trajectories) {
    ids.push_back(control
                      .Call("session.create", {{"name", tag + "-" + t.name},
                                               {"tags", {"load", tag}},
                                               {"model", model}})
                      .at("session")
                      .get<std::string>());
  }

  // Requests per connection, robots interleaved step by step; session k
  // belongs to connection k mod M, so its updates stay in order.
  const int m = std::max(1, std::min(flags.connections, flags.sessions));
  LoadFlags effective = flags;
  effective.connections = m;
  std::vector<std::vector<Request>> work(static_cast<std::size_t>(m));
  for (int t = 0; t < flags.steps; ++t) {
    for (int k = 0; k < flags.sessions; ++k) {
      const Trajectory& trajectory = dataset.trajectories[k];
      work[k % m].push_back({client::StepUpdateParams(ids[k], trajectory, t,
                                                      dataset.generating_model),
                             trajectory.StepFactors(t).size(),
                             static_cast<std::size_t>(k), t});
    }
  }
  std::atomic<std::uint64_t> sent{0};
  std::vector<std::unique_ptr<Worker>> workers;
  for (int i = 0; i < m; ++i) {
    workers.push_back(std::make_unique<Worker>(
        OpenClient(connection), std::move(work[i]), effective, i, sent));
  }

  const std::uint64_t total =
      static_cast<std::uint64_t>(flags.sessions) * flags.steps;
  const Clock::time_point start = Clock::now();
  const Clock::time_point limit =
      start + std::chrono::duration_cast<Clock::duration>(
                  std::chrono::duration<double>(flags.duration_limit_s));
  std::vector<WorkerResult> results(workers.size());
  std::atomic<int> running{m};
  std::vector<std::thread> threads;
  for (int i = 0; i < m; ++i) {
    threads.emplace_back([&, i] {
      results[i] = workers[i]->Run(start, limit);
      running.fetch_sub(1);
    });
  }
  LoadReport report;
  // Requests sent; only with the text report (csv and json are for scripts).
  ProgressBar bar(static_cast<int>(total),
                  !flags.json && flags.format == "text", "load");
  while (running.load() > 0) {
    bar.Update(static_cast<int>(sent.load()), "requests sent");
    if (flags.train_job && report.train_job.empty() &&
        report.train_job_state.empty() && sent.load() * 2 >= total) {
      try {
        report.train_job = StartTrainJob(control, ids, flags);
        report.train_job_state = "started";
      } catch (const std::exception& e) {
        report.train_job_state = std::string("not started: ") + e.what();
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  for (std::thread& t : threads) t.join();
  bar.Finish();

  Clock::time_point end = start;
  std::vector<double> latencies;
  for (const WorkerResult& r : results) {
    latencies.insert(latencies.end(), r.latencies_ms.begin(),
                     r.latencies_ms.end());
    report.requests += r.requests;
    report.factors += r.factors;
    report.errors += r.errors;
    report.time_limited = report.time_limited || r.time_limited;
    if (report.first_error.empty()) report.first_error = r.first_error;
    end = std::max(end, r.last_response);
  }
  report.duration_s = std::chrono::duration<double>(end - start).count();
  if (!flags.ack_log.empty()) {
    // Written even when the daemon died: what a restart must still hold.
    std::vector<int> acknowledged(ids.size(), 0);
    for (const WorkerResult& r : results) {
      for (const auto& [k, poses] : r.acknowledged) acknowledged[k] = poses;
    }
    std::ofstream out(flags.ack_log);
    for (std::size_t k = 0; k < ids.size(); ++k) {
      out << ids[k] << ' ' << acknowledged[k] << '\n';
    }
    if (!out) {
      std::cerr << "sigmactl: error: cannot write --ack-log " << flags.ack_log
                << "\n";
      return 2;
    }
  }
  report.latency_ms = Summarize(std::move(latencies));
  report.mode = flags.rate > 0 ? "open" : "closed";
  report.sessions = flags.sessions;
  report.steps = flags.steps;
  report.connections = m;
  report.pipeline = flags.pipeline;
  report.rate = flags.rate;

  if (!report.train_job.empty()) {
    try {
      json job = control.Call("job.get", {{"job", report.train_job}});
      const std::string state = job.value("state", "");
      if (state == "queued" || state == "running") {
        job = control.Call("job.cancel", {{"job", report.train_job}});
        report.train_job_state = state + ", cancelled at the end";
      } else {
        report.train_job_state = state;
      }
    } catch (const std::exception& e) {
      report.train_job_state = std::string("unknown: ") + e.what();
    }
  }
  if (!flags.keep_sessions) {
    try {
      for (const std::string& id : ids)
        control.Send("session.close", {{"session", id}});
      while (control.in_flight() > 0) control.ReceiveAny();
    } catch (const std::exception&) {
      // The report matters more than the tidying.
    }
  }
  std::cout << FormatLoadReport(report, flags.json ? "json" : flags.format)
            << std::flush;
  if (daemon) {
    const int status = daemon->Stop(std::chrono::seconds(10));
    if (status != 0) {
      std::cerr << "sigmactl: warning: sigmad exited with status " << status
                << "\n";
    }
  }
  if (report.errors > 0) {
    std::cerr << "sigmactl: error: " << report.errors
              << " requests failed; first: " << report.first_error << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

void AddLoadCommand(CLI::App& app, std::function<int()>& run) {
  auto flags = std::make_shared<LoadFlags>();
  CLI::App* cmd = app.add_subcommand(
      "load",
      "Load generator: throughput and latency of session updates.\n"
      "N sessions stream nav2d trajectories (one pose and its factors per\n"
      "session.update) over M connections, closed loop (--pipeline K in\n"
      "flight per connection) or open loop (--rate R); reports throughput\n"
      "and latency percentiles. Without --addr (or SIGMAD_ADDR) it runs\n"
      "its own sigmad on 127.0.0.1 and stops it after.");
  AddExamples(cmd, {"sigmactl load --sessions 64 --steps 200 --connections 8 "
                    "--pipeline 4 --format json",
                    "sigmactl load --addr 127.0.0.1:7474 --rate 3000 "
                    "--train-job"});
  AddConnectionFlags(cmd, flags->connection);
  cmd->add_option("--sigmad", flags->sigmad,
                  "The daemon to start without --addr (default: sigmad "
                  "beside sigmactl)");
  cmd->add_option("--sessions", flags->sessions, "Concurrent sessions N")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--steps", flags->steps, "Poses per session T")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--connections", flags->connections, "Connections M")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--pipeline", flags->pipeline,
                  "Closed loop: requests in flight per connection K")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--rate", flags->rate,
                  "Open loop: requests per second in all (0: closed loop)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--train-job", flags->train_job,
                "Run a training job (learn.start, fd) on the first quarter "
                "of the sessions once half the updates are sent");
  cmd->add_option("--train-iterations", flags->train_iterations,
                  "Iterations of the --train-job")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--duration-limit", flags->duration_limit_s,
                  "Stop sending after this many seconds")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--format", flags->format, "text, csv or json")
      ->capture_default_str()
      ->check(CLI::IsMember({"text", "csv", "json"}));
  cmd->add_flag("--json", flags->json, "The same as --format json");
  cmd->add_option("--seed", flags->seed, "Seed of the generated trajectories")
      ->capture_default_str();
  cmd->add_option("--ack-log", flags->ack_log,
                  "Write \"<session> <poses acknowledged>\" per session to "
                  "FILE at the end, also when the daemon died (for crash "
                  "tests: a restarted daemon must still hold them)");
  cmd->add_flag("--keep-sessions", flags->keep_sessions,
                "Leave the sessions open at the end");
  cmd->callback([flags, &run] { run = [flags] { return RunLoad(*flags); }; });
}

}  // namespace sigmad::cli
