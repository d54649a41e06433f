#include "cli/load/load_command.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <thread>

#include "cli/daemon/connection.h"
#include "cli/load/daemon_process.h"
#include "cli/load/load_report.h"
#include "cli/load/load_worker.h"
#include "cli/output/help_text.h"
#include "cli/output/progress_bar.h"
#include "lib/wire.h"
#include "sigmad/data/nav2d.h"
#include "sigmad/error.h"
#include "sigmad/proto/model_json.h"
#include "sigmad/util/process_cpu.h"

namespace sigmad::cli {
namespace {

using Clock = LoadClock;
using nlohmann::json;

struct LoadFlags {
  ConnectionFlags connection;
  std::string sigmad;
  int sessions = 16;
  int steps = 100;
  // 64 requests in flight: enough to keep a durable daemon's group commit
  // busy, so that the figures are the daemon's and not one fdatasync's.
  int connections = 8;
  int pipeline = 8;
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

// One session per trajectory, tagged "load" and this run's own tag; their
// ids in the trajectories' order.
std::vector<std::string> CreateSessions(client::Client& control,
                                        const Dataset& dataset) {
  const json model = ObservationModelToJson(dataset.generating_model);
  const std::string tag = "load-" + std::to_string(::getpid());
  std::vector<std::string> ids;
  for (const Trajectory& t : dataset.trajectories) {
    ids.push_back(control
                      .Call("session.create", {{"name", tag + "-" + t.name},
                                               {"tags", {"load", tag}},
                                               {"model", model}})
                      .at("session")
                      .get<std::string>());
  }
  return ids;
}

// Requests per connection, robots interleaved step by step; session k
// belongs to connection k mod m, so its updates stay in order. Each is
// serialized here, before the measured phase.
std::vector<std::vector<LoadRequest>> SplitWork(
    const Dataset& dataset, const std::vector<std::string>& ids,
    const LoadFlags& flags, int m) {
  std::vector<std::vector<LoadRequest>> work(static_cast<std::size_t>(m));
  for (int t = 0; t < flags.steps; ++t) {
    for (int k = 0; k < flags.sessions; ++k) {
      const Trajectory& trajectory = dataset.trajectories[k];
      const json params = client::StepUpdateParams(ids[k], trajectory, t,
                                                   dataset.generating_model);
      work[k % m].push_back({params.dump(), trajectory.StepFactors(t).size(),
                             static_cast<std::size_t>(k), t});
    }
  }
  return work;
}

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

// The daemon's CPU seconds so far (server.stats' cpu_s, user + system), or
// nothing if it cannot say: gone, or a daemon too old to report them.
std::optional<double> ServerCpuSeconds(client::Client& control) {
  try {
    const json cpu = control.Call("server.stats", json::object()).at("cpu_s");
    return cpu.at("user").get<double>() + cpu.at("system").get<double>();
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// Adds the workers' counts and latencies to the report; its duration runs
// from `start` to the last answer.
void Tally(const std::vector<WorkerResult>& results, Clock::time_point start,
           LoadReport* report) {
  Clock::time_point end = start;
  std::vector<double> latencies;
  for (const WorkerResult& r : results) {
    latencies.insert(latencies.end(), r.latencies_ms.begin(),
                     r.latencies_ms.end());
    report->requests += r.requests;
    report->factors += r.factors;
    report->errors += r.errors;
    report->time_limited = report->time_limited || r.time_limited;
    if (report->first_error.empty()) report->first_error = r.first_error;
    end = std::max(end, r.last_response);
  }
  report->duration_s = std::chrono::duration<double>(end - start).count();
  report->latency_ms = Summarize(std::move(latencies));
}

// The measured phase: the workers on their threads, the progress bar, the
// training job once half the requests are sent (`sent` counts them); and
// the CPU time the daemon and this process spent meanwhile. Fills in the
// report's figures.
std::vector<WorkerResult> RunPhase(
    std::vector<std::unique_ptr<LoadWorker>>& workers,
    std::atomic<std::uint64_t>& sent, client::Client& control,
    const std::vector<std::string>& ids, const LoadFlags& flags,
    LoadReport* report) {
  const std::uint64_t total =
      static_cast<std::uint64_t>(flags.sessions) * flags.steps;
  const std::optional<double> server_cpu_before = ServerCpuSeconds(control);
  const double client_cpu_before = ProcessCpuTime().total_s();
  const Clock::time_point start = Clock::now();
  const Clock::time_point limit =
      start + std::chrono::duration_cast<Clock::duration>(
                  std::chrono::duration<double>(flags.duration_limit_s));
  std::vector<WorkerResult> results(workers.size());
  std::atomic<std::size_t> running{workers.size()};
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < workers.size(); ++i) {
    threads.emplace_back([&, i] {
      results[i] = workers[i]->Run(start, limit);
      running.fetch_sub(1);
    });
  }
  // Requests sent; only with the text report (csv and json are for scripts).
  ProgressBar bar(static_cast<int>(total),
                  !flags.json && flags.format == "text", "load");
  while (running.load() > 0) {
    bar.Update(static_cast<int>(sent.load()), "requests sent");
    if (flags.train_job && report->train_job.empty() &&
        report->train_job_state.empty() && sent.load() * 2 >= total) {
      try {
        report->train_job = StartTrainJob(control, ids, flags);
        report->train_job_state = "started";
      } catch (const std::exception& e) {
        report->train_job_state = std::string("not started: ") + e.what();
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  for (std::thread& t : threads) t.join();
  report->client_cpu_s = ProcessCpuTime().total_s() - client_cpu_before;
  const std::optional<double> server_cpu_after = ServerCpuSeconds(control);
  if (server_cpu_before && server_cpu_after) {
    report->server_cpu_s = *server_cpu_after - *server_cpu_before;
  }
  bar.Finish();
  Tally(results, start, report);
  return results;
}

// "<session> <poses acknowledged>" a line. False if it cannot be written.
bool WriteAckLog(const std::string& path, const std::vector<std::string>& ids,
                 const std::vector<WorkerResult>& results) {
  std::vector<int> acknowledged(ids.size(), 0);
  for (const WorkerResult& r : results) {
    for (const auto& [k, poses] : r.acknowledged) acknowledged[k] = poses;
  }
  std::ofstream out(path);
  for (std::size_t k = 0; k < ids.size(); ++k) {
    out << ids[k] << ' ' << acknowledged[k] << '\n';
  }
  return static_cast<bool>(out);
}

// The training job's state at the end; cancelled if it still runs.
void SettleTrainJob(client::Client& control, LoadReport* report) {
  try {
    json job = control.Call("job.get", {{"job", report->train_job}});
    const std::string state = job.value("state", "");
    if (state == "queued" || state == "running") {
      job = control.Call("job.cancel", {{"job", report->train_job}});
      report->train_job_state = state + ", cancelled at the end";
    } else {
      report->train_job_state = state;
    }
  } catch (const std::exception& e) {
    report->train_job_state = std::string("unknown: ") + e.what();
  }
}

void CloseSessions(client::Client& control,
                   const std::vector<std::string>& ids) {
  try {
    for (const std::string& id : ids) {
      control.Send("session.close", {{"session", id}});
    }
    while (control.in_flight() > 0) control.ReceiveAny();
  } catch (const std::exception&) {
    // The report matters more than the tidying.
  }
}

// The daemon to measure: "--addr"; else "own" with --sigmad (SIGMAD_ADDR
// set or not); else "SIGMAD_ADDR" when it is set; else "own".
std::string DaemonSource(const LoadFlags& flags) {
  if (!flags.connection.addr.empty()) {
    if (!flags.sigmad.empty()) {
      throw InvalidArgumentError(
          "--addr measures a running daemon and --sigmad starts one: give "
          "one of them");
    }
    return "--addr";
  }
  if (!flags.sigmad.empty() || !AddressGiven("")) return "own";
  return "SIGMAD_ADDR";
}

int RunLoad(const LoadFlags& flags) {
  Nav2dOptions options = Nav2dOptions::Preset("d1");
  options.trajectories = flags.sessions;
  options.steps = flags.steps;
  options.seed = flags.seed;
  const Dataset dataset = GenerateNav2d(options);

  std::optional<DaemonProcess> daemon;
  ConnectionFlags connection = flags.connection;
  LoadReport report;
  report.daemon_source = DaemonSource(flags);
  if (report.daemon_source == "own") {
    // The daemon it starts serves plain TCP, whatever SIGMAD_TLS says.
    if (flags.connection.tls.tls) {
      throw InvalidArgumentError(
          "--tls needs --addr: the daemon sigmactl load starts serves plain "
          "TCP");
    }
    connection.tls.off = true;
    daemon.emplace(DaemonProcess::Start(
        flags.sigmad.empty() ? SigmadBesideSelf() : flags.sigmad,
        std::chrono::seconds(15)));
    connection.addr = daemon->address();
  }
  report.daemon = ResolveAddress(connection.addr);

  client::Client control = OpenClient(connection);
  const std::vector<std::string> ids = CreateSessions(control, dataset);
  const int m = std::max(1, std::min(flags.connections, flags.sessions));
  std::vector<std::vector<LoadRequest>> work =
      SplitWork(dataset, ids, flags, m);
  const LoadPace pace{m, flags.pipeline, flags.rate};
  std::atomic<std::uint64_t> sent{0};
  std::vector<std::unique_ptr<LoadWorker>> workers;
  for (int i = 0; i < m; ++i) {
    workers.push_back(std::make_unique<LoadWorker>(
        OpenClient(connection), std::move(work[i]), pace, i, sent));
  }

  const std::vector<WorkerResult> results =
      RunPhase(workers, sent, control, ids, flags, &report);
  // Written even when the daemon died: what a restart must still hold.
  if (!flags.ack_log.empty() && !WriteAckLog(flags.ack_log, ids, results)) {
    std::cerr << "sigmactl: error: cannot write --ack-log " << flags.ack_log
              << "\n";
    return 2;
  }
  report.mode = flags.rate > 0 ? "open" : "closed";
  report.sessions = flags.sessions;
  report.steps = flags.steps;
  report.connections = m;
  report.pipeline = flags.pipeline;
  report.rate = flags.rate;
  if (!report.train_job.empty()) SettleTrainJob(control, &report);
  if (!flags.keep_sessions) CloseSessions(control, ids);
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
      "flight per connection) or open loop (--rate R); reports throughput,\n"
      "latency percentiles and the CPU microseconds per request of the\n"
      "daemon and of sigmactl itself. The daemon measured: the one at\n"
      "--addr; else its own with --sigmad; else the one at SIGMAD_ADDR\n"
      "when that is set; else its own. Its own is a sigmad started on\n"
      "127.0.0.1 for this run (an ephemeral port, a temporary data\n"
      "directory) and stopped after. The report names the daemon and\n"
      "which it was.\n"
      "The defaults keep 64 requests in flight (8 connections x 8), which\n"
      "is what a durable daemon needs to fill its group commits; with\n"
      "--connections 4 --pipeline 1 the rate is that of 4 clients each\n"
      "waiting for an fdatasync (a latency figure, not a capacity one).");
  AddExamples(cmd, {"sigmactl load --sessions 64 --steps 200 --connections 8 "
                    "--pipeline 4 --format json",
                    "sigmactl load --addr 127.0.0.1:7474 --rate 3000 "
                    "--train-job"});
  AddConnectionFlags(cmd, flags->connection);
  cmd->add_option("--sigmad", flags->sigmad,
                  "Start this sigmad binary for the run, even with "
                  "SIGMAD_ADDR set (not with --addr; without --addr or "
                  "SIGMAD_ADDR: sigmad beside sigmactl)");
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
