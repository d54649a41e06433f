#include "cli/daemon/online_commands.h"

#include <algorithm>
#include <chrono>
#include <iomanip>
#include <iostream>
#include <memory>

#include "cli/daemon/connection.h"
#include "cli/daemon/replica_selection.h"
#include "cli/daemon/replicas.h"
#include "cli/files/model_option.h"
#include "cli/output/help_text.h"
#include "cli/output/model_text.h"
#include "cli/output/progress_bar.h"
#include "lib/wire.h"
#include "sigmad/error.h"
#include "sigmad/proto/model_json.h"

namespace sigmad::cli {
namespace {

using nlohmann::json;

struct PingFlags {
  ConnectionFlags connection;
  bool json = false;
};

json PingOne(const std::string& address, const PingFlags& flags) {
  const auto start = std::chrono::steady_clock::now();
  client::Client c = Connect(address, flags.connection);
  const auto connected = std::chrono::steady_clock::now();
  const json hello = SayHello(c);
  const auto end = std::chrono::steady_clock::now();
  // A daemon that answers but refuses writes (its data directory full, a
  // failed sync) is not healthy: the probes that call ping say so.
  const json store =
      c.Call("server.stats", json::object()).value("store", json::object());
  if (store.value("state", "ok") != "ok") {
    throw IoError("sigmad at " + c.address() +
                  " answers but its store refuses writes (" +
                  store.value("last_error", std::string()) +
                  "); it retries every second and takes writes again by "
                  "itself once a write succeeds");
  }
  const double rtt_ms =
      std::chrono::duration<double, std::milli>(end - connected).count();
  const double connect_ms =
      std::chrono::duration<double, std::milli>(connected - start).count();
  const json result = {{"address", c.address()},
                       {"server", hello.value("server", "")},
                       {"version", hello.value("version", "")},
                       {"protocol", hello.value("protocol", 0)},
                       {"round_trip_ms", rtt_ms},
                       {"connect_ms", connect_ms},
                       {"store", store.value("state", "off")},
                       {"limits", hello.value("limits", json::object())}};
  if (!flags.json) {
    std::cout << std::setprecision(3) << hello.value("server", "?") << " "
              << hello.value("version", "?") << " (protocol "
              << hello.value("protocol", 0) << ") at " << c.address()
              << ": round trip " << rtt_ms << " ms (connect " << connect_ms
              << " ms)" << std::endl;
  }
  return result;
}

// Every replica in turn; the first that does not answer fails the command.
int RunPing(const PingFlags& flags) {
  const Replicas replicas(flags.connection);
  json all = json::array();
  for (const std::string& replica : replicas.names()) {
    all.push_back(PingOne(replica, flags));
  }
  if (flags.json)
    PrintJson(replicas.several() ? json{{"replicas", all}} : all[0]);
  return 0;
}

struct SessionsFlags {
  ConnectionFlags connection;
  std::string tag;
  bool json = false;
};

// Every replica's sessions, ids qualified when there are several.
int RunSessions(const SessionsFlags& flags) {
  Replicas replicas(flags.connection);
  json params = json::object();
  if (!flags.tag.empty()) params["tag"] = flags.tag;
  json result = {{"sessions", json::array()}};
  for (const std::string& replica : replicas.names()) {
    json list = replicas.At(replica).Call("session.list", params);
    for (json& s : list.at("sessions")) {
      if (replicas.several()) {
        s["session"] = replicas.Qualify(s.at("session"), replica);
        s["replica"] = replica;
      }
      result["sessions"].push_back(std::move(s));
    }
  }
  if (flags.json) {
    PrintJson(result);
    return 0;
  }
  const json& sessions = result.at("sessions");
  const int width = replicas.several() ? 28 : 10;
  std::cout << std::left << std::setw(width) << "SESSION" << std::setw(20)
            << "NAME" << std::setw(16) << "TAGS" << std::right << std::setw(8)
            << "POSES" << std::setw(9) << "FACTORS"
            << "\n";
  for (const json& s : sessions) {
    std::string tags;
    const json tag_list = s.value("tags", json::array());
    for (const json& t : tag_list) {
      if (!tags.empty()) tags += ',';
      tags += t.get<std::string>();
    }
    std::cout << std::left << std::setw(width)
              << Human(s.value("session", json())) << std::setw(20)
              << Human(s.value("name", json())) << std::setw(16)
              << (tags.empty() ? "-" : tags) << std::right << std::setw(8)
              << Human(s.value("poses", json())) << std::setw(9)
              << Human(s.value("factors", json())) << "\n";
  }
  std::cout << sessions.size() << " session"
            << (sessions.size() == 1 ? "" : "s") << "\n";
  return 0;
}

struct GradientFlags {
  ConnectionFlags connection;
  std::string sessions;
  std::string tag;
  std::string method = "fd";
  std::string loss = "smoothed";
  double lambda = 0.0;
  std::string model_file;
  bool json = false;
};

// The selection of --sessions a,b or --tag t.
json Selection(const std::string& sessions, const std::string& tag,
               const char* what) {
  if (!sessions.empty() && !tag.empty()) {
    throw InvalidArgumentError(std::string("give either ") + what +
                               "-sessions or " + what + "-tag, not both");
  }
  if (!sessions.empty()) return {{"sessions", client::SplitList(sessions)}};
  if (!tag.empty()) return {{"tag", tag}};
  throw InvalidArgumentError("no sessions: give --sessions a,b or --tag t");
}

// All-ones sigmas for the learned types of the first selected session.
json OnesForSelection(client::Client& c, const json& selection) {
  std::string first;
  if (selection.contains("sessions")) {
    first = selection["sessions"].at(0).get<std::string>();
  } else {
    const json list = c.Call("session.list", {{"tag", selection["tag"]}});
    if (list.at("sessions").empty()) {
      throw InvalidArgumentError("no session has the tag '" +
                                 selection["tag"].get<std::string>() + "'");
    }
    first = list["sessions"][0].at("session").get<std::string>();
  }
  const json info = c.Call("session.info", {{"session", first}});
  std::vector<std::string> types;
  const json session_model = info.value("model", json::object());
  for (const auto& [type, sigmas] : session_model.items()) {
    if (type != "prior") types.push_back(type);
  }
  if (types.empty()) types = {"odom", "gps"};
  return client::OnesModel(types);
}

void PrintModel(const char* label, const json& model) {
  std::cout << ModelText(label, model);
}

int RunGradient(const GradientFlags& flags) {
  json selection = Selection(flags.sessions, flags.tag, "--");
  Replicas replicas(flags.connection);
  client::Client& c = replicas.At(ReplicaOfSelections(replicas, {&selection}));
  json model =
      flags.model_file.empty()
          ? OnesForSelection(c, selection)
          : ObservationModelToJson(ReadModelFile(flags.model_file).sigmas);
  json params = {{"train", selection},
                 {"model", model},
                 {"method", flags.method},
                 {"loss", flags.loss}};
  if (flags.lambda != 0.0) params["lambda"] = flags.lambda;
  ProgressBar bar(0, !flags.json, "gradient " + flags.method);
  const json result = c.Call("learn.gradient", params);
  bar.Finish();
  if (flags.json) {
    PrintJson(result);
    return 0;
  }
  std::cout << std::setprecision(6) << "loss      " << Human(result.at("loss"))
            << "  (" << flags.method << ")\n";
  PrintModel("at        ", model);
  const json& names = result.at("parameters");
  const json& gradient = result.at("gradient");
  for (std::size_t i = 0; i < names.size() && i < gradient.size(); ++i) {
    std::cout << "  d/d " << std::left << std::setw(10)
              << names[i].get<std::string>() << std::right << std::setw(14)
              << gradient[i].get<double>() << "\n";
  }
  if (result.contains("train")) {
    const json& t = result["train"];
    std::cout << "train     rmse_t " << Human(t.value("rmse_t", json()))
              << " m, rmse_t_axis " << Human(t.value("rmse_t_axis", json()))
              << " m, rmse_r " << Human(t.value("rmse_r", json())) << " rad\n";
  }
  return 0;
}

struct JobsFlags {
  ConnectionFlags connection;
  std::string cancel;
  std::string resume;
  std::string wait;
  double wait_s = 30.0;
  bool json = false;
};

void PrintJob(const json& job) {
  const std::string id = Human(job.value("job", json()));
  std::cout << std::left
            << std::setw(std::max<int>(8, static_cast<int>(id.size()) + 1))
            << id << std::setw(12) << Human(job.value("state", json()))
            << std::setw(11) << Human(job.value("method", json())) << std::right
            << std::setw(5) << Human(job.value("iteration", json())) << "/"
            << std::left << std::setw(6)
            << Human(job.value("iterations", json())) << "loss "
            << Human(job.value("loss", json()));
  if (job.contains("error")) std::cout << "  error: " << Human(job["error"]);
  std::cout << "\n";
}

// A job id as given (ID@HOST:PORT with several replicas), or for "latest"
// the newest job on the one daemon (job.list lists jobs in the order they
// were started; replicas share no clock, so several have no newest).
ReplicaId ResolveJob(Replicas& replicas, const std::string& job) {
  if (job != "latest") return replicas.Resolve(job, "job");
  if (replicas.several()) {
    throw InvalidArgumentError(
        "job 'latest' is per daemon and " +
        std::to_string(replicas.names().size()) +
        " addresses were given: name the job as ID@HOST:PORT (sigmactl jobs "
        "lists them)");
  }
  const std::string& replica = replicas.names().front();
  const json list = replicas.At(replica).Call("job.list", json::object());
  const json jobs = list.value("jobs", json::array());
  if (jobs.empty()) {
    throw InvalidArgumentError("job 'latest': the daemon has no jobs");
  }
  return {replica, jobs.back().at("job").get<std::string>()};
}

// job.list of every replica, ids qualified when there are several.
json ListJobs(Replicas& replicas) {
  json all = {{"jobs", json::array()}};
  for (const std::string& replica : replicas.names()) {
    json list = replicas.At(replica).Call("job.list", json::object());
    for (json& job : list.at("jobs")) {
      job["job"] = replicas.Qualify(job.at("job"), replica);
      all["jobs"].push_back(std::move(job));
    }
  }
  return all;
}

// The job's method on its replica, with its id as given back.
json CallJob(Replicas& replicas, const std::string& method,
             const std::string& job) {
  const ReplicaId where = ResolveJob(replicas, job);
  json result = replicas.At(where.replica).Call(method, {{"job", where.id}});
  result["job"] = replicas.Qualify(where.id, where.replica);
  return result;
}

int RunJobs(const JobsFlags& flags) {
  Replicas replicas(flags.connection);
  json result;
  if (!flags.cancel.empty()) {
    result = CallJob(replicas, "job.cancel", flags.cancel);
  } else if (!flags.resume.empty()) {
    result = CallJob(replicas, "job.resume", flags.resume);
  } else if (!flags.wait.empty()) {
    const ReplicaId where = ResolveJob(replicas, flags.wait);
    const std::string job = replicas.Qualify(where.id, where.replica);
    client::Client& c = replicas.At(where.replica);
    c.set_timeout(
        c.timeout() +
        std::chrono::milliseconds(static_cast<long long>(flags.wait_s * 1e3)));
    ProgressBar bar(0, !flags.json, "waiting for job " + job);
    result =
        c.Call("job.wait", {{"job", where.id}, {"timeout_s", flags.wait_s}});
    result["job"] = job;
  } else {
    result = ListJobs(replicas);
  }
  if (flags.json) {
    PrintJson(result);
    return 0;
  }
  if (result.contains("jobs")) {
    for (const json& job : result["jobs"]) PrintJob(job);
    std::cout << result["jobs"].size() << " job"
              << (result["jobs"].size() == 1 ? "" : "s") << "\n";
  } else {
    PrintJob(result);
  }
  return 0;
}

struct ModelFlags {
  ConnectionFlags connection;
  std::string job;
  std::string session;
  std::string out;
  bool json = false;
};

int RunModel(const ModelFlags& flags) {
  if (flags.job.empty() == flags.session.empty()) {
    throw InvalidArgumentError("give exactly one of --job ID or --session ID");
  }
  Replicas replicas(flags.connection);
  const ReplicaId where = flags.job.empty()
                              ? replicas.Resolve(flags.session, "session")
                              : ResolveJob(replicas, flags.job);
  client::Client& c = replicas.At(where.replica);
  const std::string job = flags.job.empty() ? std::string() : where.id;
  const json params =
      job.empty() ? json{{"session", where.id}} : json{{"job", job}};
  const json result = c.Call("model.get", params);
  if (!flags.out.empty()) {
    ModelFile file;
    file.method = "session";
    if (!job.empty()) {
      file.method = c.Call("job.get", {{"job", job}}).value("method", "");
    }
    file.sigmas = ObservationModelFromJson(result.at("model"), "model.get");
    file.rescaled =
        result.contains("model_rescaled")
            ? ObservationModelFromJson(result["model_rescaled"], "model.get")
            : file.sigmas;
    file.scale = result.value("scale", 1.0);
    WriteModelFile(file, flags.out);
  }
  if (flags.json) {
    PrintJson(result);
    return 0;
  }
  std::cout << std::setprecision(4);
  PrintModel("sigmas     ", result.at("model"));
  if (result.contains("model_rescaled")) {
    PrintModel("rescaled   ", result["model_rescaled"]);
    std::cout << "scale       " << Human(result.value("scale", json())) << "\n";
  }
  const json covariances = result.value("covariances", json::object());
  for (const auto& [type, matrix] : covariances.items()) {
    std::cout << "covariance " << type << "\n";
    for (const json& row : matrix) {
      std::cout << "  ";
      for (const json& v : row) {
        std::cout << std::setw(12) << v.get<double>();
      }
      std::cout << "\n";
    }
  }
  if (!flags.out.empty()) std::cout << "wrote       " << flags.out << "\n";
  return 0;
}

struct StatsFlags {
  ConnectionFlags connection;
  bool json = false;
};

void PrintFlat(const std::string& prefix, const json& j) {
  if (j.is_object()) {
    for (const auto& [key, value] : j.items()) {
      PrintFlat(prefix.empty() ? key : prefix + "." + key, value);
    }
    return;
  }
  // Wide enough for a replica's qualified keys too.
  const int width = std::max<int>(22, static_cast<int>(prefix.size()) + 1);
  std::cout << std::left << std::setw(width) << prefix << Human(j) << "\n";
}

// server.stats of each replica; with several, keyed by replica.
int RunStats(const StatsFlags& flags) {
  Replicas replicas(flags.connection);
  json all = json::object();
  for (const std::string& replica : replicas.names()) {
    all[replica] = replicas.At(replica).Call("server.stats", json::object());
  }
  const json result =
      replicas.several() ? json{{"replicas", all}} : all.begin().value();
  if (flags.json) {
    PrintJson(result);
  } else {
    PrintFlat("", result);
  }
  return 0;
}

void AddPingCommand(CLI::App& app, std::function<int()>& run) {
  auto flags = std::make_shared<PingFlags>();
  CLI::App* cmd = app.add_subcommand(
      "ping",
      "Say hello to a daemon: its name, version and round trip.\n"
      "Fails (exit 1) while the daemon's store refuses writes (a full\n"
      "disk, a failed sync): the health check of the image and the probes.");
  AddExamples(cmd, {"sigmactl ping --addr 127.0.0.1:7474",
                    "SIGMAD_ADDR=127.0.0.1:7474 sigmactl ping --json"});
  AddConnectionFlags(cmd, flags->connection);
  cmd->add_flag("--json", flags->json,
                "One JSON object, with the limits the daemon enforces as hello "
                "gives them (max_sessions, max_memory_bytes, ...)");
  cmd->callback([flags, &run] { run = [flags] { return RunPing(*flags); }; });
}

void AddSessionsCommand(CLI::App& app, std::function<int()>& run) {
  auto flags = std::make_shared<SessionsFlags>();
  CLI::App* cmd =
      app.add_subcommand("sessions",
                         "List the daemon's sessions: id, name, tags, poses "
                         "and factors.");
  AddExamples(cmd, {"sigmactl sessions",
                    "sigmactl sessions --tag train "
                    "--json"});
  AddConnectionFlags(cmd, flags->connection);
  cmd->add_option("--tag", flags->tag, "Only the sessions with this tag");
  cmd->add_flag("--json", flags->json, "session.list's result");
  cmd->callback(
      [flags, &run] { run = [flags] { return RunSessions(*flags); }; });
}

void AddGradientCommand(CLI::App& app, std::function<int()>& run) {
  auto flags = std::make_shared<GradientFlags>();
  CLI::App* cmd = app.add_subcommand(
      "gradient",
      "The tracking loss and its gradient over sessions.\n"
      "One synchronous learn.gradient, at all-ones sigmas or at a model\n"
      "file's.");
  AddExamples(cmd, {"sigmactl gradient --tag train --method ift",
                    "sigmactl gradient --sessions s-1,s-2 --method fd "
                    "--model model.json --json"});
  AddConnectionFlags(cmd, flags->connection);
  cmd->add_option("--sessions", flags->sessions, "Session ids, a,b,...");
  cmd->add_option("--tag", flags->tag, "Sessions with this tag");
  cmd->add_option("--method", flags->method, "fd, fd-central or ift")
      ->capture_default_str()
      ->check(CLI::IsMember({"fd", "fd-central", "ift"}));
  cmd->add_option("--loss", flags->loss, "smoothed or online")
      ->capture_default_str()
      ->check(CLI::IsMember({"smoothed", "online"}));
  cmd->add_option("--lambda", flags->lambda, "Weight of lambda*|theta|^2")
      ->capture_default_str();
  AddModelOption(cmd, flags->model_file,
                 "Sigmas from a model file (default: all ones)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--json", flags->json, "learn.gradient's result");
  cmd->callback(
      [flags, &run] { run = [flags] { return RunGradient(*flags); }; });
}

void AddJobsCommand(CLI::App& app, std::function<int()>& run) {
  auto flags = std::make_shared<JobsFlags>();
  CLI::App* cmd = app.add_subcommand(
      "jobs",
      "List training jobs; cancel, resume or wait for one.\n"
      "With several --addr replicas: every replica's, as ID@HOST:PORT.");
  AddExamples(cmd,
              {"sigmactl jobs",
               "sigmactl jobs --wait j-1 --wait-s 600 "
               "--json",
               "sigmactl jobs --cancel j-1", "sigmactl jobs --resume latest"});
  AddConnectionFlags(cmd, flags->connection);
  CLI::Option* cancel = cmd->add_option(
      "--cancel", flags->cancel, "Cancel this job ('latest': the newest)");
  CLI::Option* resume = cmd->add_option(
      "--resume", flags->resume,
      "Resume this interrupted job from its last checkpoint ('latest': "
      "the newest)");
  resume->excludes(cancel);
  cmd->add_option("--wait", flags->wait,
                  "Wait for this job to end ('latest': the newest)")
      ->excludes(cancel)
      ->excludes(resume);
  cmd->add_option("--wait-s", flags->wait_s,
                  "Longest wait of --wait, in seconds")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--json", flags->json, "The method's result");
  cmd->callback([flags, &run] { run = [flags] { return RunJobs(*flags); }; });
}

void AddModelCommand(CLI::App& app, std::function<int()>& run) {
  auto flags = std::make_shared<ModelFlags>();
  CLI::App* cmd = app.add_subcommand(
      "model", "A job's learned model or a session's model, with covariances.");
  AddExamples(cmd, {"sigmactl model --job j-1 --out model.json",
                    "sigmactl model --job latest",
                    "sigmactl model --session s-1 --json"});
  AddConnectionFlags(cmd, flags->connection);
  cmd->add_option("--job", flags->job,
                  "Job id (ID@HOST:PORT with several --addr replicas), or "
                  "'latest' for the newest job");
  cmd->add_option("--session", flags->session,
                  "Session id (ID@HOST:PORT with several --addr replicas)");
  cmd->add_option("--out,-o", flags->out, "Write a model file");
  cmd->add_flag("--json", flags->json, "model.get's result");
  cmd->callback([flags, &run] { run = [flags] { return RunModel(*flags); }; });
}

void AddStatsCommand(CLI::App& app, std::function<int()>& run) {
  auto flags = std::make_shared<StatsFlags>();
  CLI::App* cmd = app.add_subcommand(
      "stats", "The daemon's counters: sessions, updates, jobs, uptime.");
  AddExamples(cmd, {"sigmactl stats", "sigmactl stats --json"});
  AddConnectionFlags(cmd, flags->connection);
  cmd->add_flag("--json", flags->json, "server.stats's result");
  cmd->callback([flags, &run] { run = [flags] { return RunStats(*flags); }; });
}

}  // namespace

void AddOnlineCommands(CLI::App& app, std::function<int()>& run) {
  AddPingCommand(app, run);
  AddSessionsCommand(app, run);
  AddGradientCommand(app, run);
  AddJobsCommand(app, run);
  AddModelCommand(app, run);
  AddStatsCommand(app, run);
}

}  // namespace sigmad::cli
