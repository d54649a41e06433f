#include "cli/daemon/learn_online.h"

#include <chrono>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli/daemon/connection.h"
#include "cli/daemon/iteration_lines.h"
#include "cli/daemon/replica_selection.h"
#include "cli/daemon/replicas.h"
#include "cli/output/model_text.h"
#include "cli/output/progress_bar.h"
#include "lib/wire.h"
#include "sigmad/error.h"
#include "sigmad/proto/model_json.h"

namespace sigmad::cli {
namespace {

using nlohmann::json;

json SelectionOf(const std::string& sessions, const std::string& tag,
                 const std::string& what) {
  if (!sessions.empty() && !tag.empty()) {
    throw InvalidArgumentError("give either --" + what + "-sessions or --" +
                               what + "-tag, not both");
  }
  if (!sessions.empty()) return {{"sessions", client::SplitList(sessions)}};
  return {{"tag", tag}};
}

json InitModel(const std::string& init) {
  const std::vector<std::string> items = client::SplitList(init);
  if (items.size() != 6) {
    throw InvalidArgumentError(
        "--init: give 6 sigmas online (odom x,y,theta then gps x,y,theta), "
        "got " +
        std::to_string(items.size()));
  }
  std::vector<double> v;
  for (const std::string& item : items) {
    std::size_t used = 0;
    double x = 0.0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size()) {
      throw InvalidArgumentError("--init: '" + item + "' is not a number");
    }
    v.push_back(x);
  }
  return {{"odom", {v[0], v[1], v[2]}}, {"gps", {v[3], v[4], v[5]}}};
}

bool Finished(const std::string& state) {
  return state == "succeeded" || state == "failed" || state == "cancelled" ||
         state == "interrupted";
}

// As embedded `learn` writes them: rmse_r only where it was measured (a
// ground truth with headings).
std::string ErrorsLine(const json& e) {
  std::string line = "rmse_t " + Human(e.value("rmse_t", json())) +
                     " m, rmse_t_axis " +
                     Human(e.value("rmse_t_axis", json())) + " m";
  if (!e.value("rmse_r", json()).is_null()) {
    line += ", rmse_r " + Human(e["rmse_r"]) + " rad";
  }
  return line;
}

// Whether an Errors object of the result lacks rmse_r (no heading truth).
bool NoHeading(const json& result, const char* set) {
  return result.contains(set) && result[set].value("rmse_r", json()).is_null();
}

// The start the daemon takes without "init": every sigma 1 over the
// training sessions' factor types, which are the learned model's.
json OnesOver(const json& learned) {
  json ones = json::object();
  for (const auto& [name, value] : learned.items()) {
    if (const std::optional<FactorType> type = ParseFactorType(name)) {
      ones[name] = std::vector<double>(FactorDim(*type), 1.0);
    }
  }
  return ones;
}

// The ids a selection ({"sessions": [...]} or {"tag": t}) names on `c`.
std::vector<std::string> SelectedIds(client::Client& c, const json& selection) {
  if (selection.contains("sessions")) {
    return selection["sessions"].get<std::vector<std::string>>();
  }
  std::vector<std::string> ids;
  const json list = c.Call("session.list", {{"tag", selection.at("tag")}});
  for (const json& s : list.at("sessions")) ids.push_back(s.at("session"));
  return ids;
}

// --init-model data online: the model the training sessions were created
// with (stream's: the dataset file's generating model unless --model), the
// same for every one of them.
json SessionsModel(client::Client& c, const json& selection) {
  const std::vector<std::string> ids = SelectedIds(c, selection);
  if (ids.empty()) {
    throw InvalidArgumentError(
        "--init-model data: no training session to take the model from");
  }
  json model;
  for (const std::string& id : ids) {
    json own = c.Call("session.info", {{"session", id}}).at("model");
    if (model.is_null()) {
      model = std::move(own);
    } else if (own != model) {
      throw InvalidArgumentError(
          "--init-model data: sessions " + ids.front() + " and " + id +
          " have different models; give --init-model FILE");
    }
  }
  return model;
}

// On stderr, when the default start (every sigma 1) drops what the first
// training session's model has: a bias, a kernel (the Plaza files' model).
void WarnOfTheDefaultStart(client::Client& c, const json& selection) {
  const std::vector<std::string> ids = SelectedIds(c, selection);
  if (ids.empty()) return;  // the daemon's error says so
  const json model =
      c.Call("session.info", {{"session", ids.front()}}).at("model");
  const std::string beyond =
      BeyondSigmas(ObservationModelFromJson(model, "session " + ids.front()));
  if (beyond.empty()) return;
  std::cerr << "sigmactl: warning: the job starts from every sigma 1, "
               "without the "
            << beyond << " of the training sessions' model: --init-model "
            << "data starts from that model\n";
}

// learn.start's params for the flags.
json StartParams(const OnlineLearnFlags& flags,
                 const OnlineLearnSettings& settings) {
  json params = {
      {"train", SelectionOf(flags.train_sessions, flags.train_tag, "train")},
      {"method", settings.method},
      {"optimizer", settings.optimizer},
      {"iterations", settings.iterations},
      {"lr", settings.learning_rate},
      {"mle_prior", settings.mle_prior}};
  if (!flags.test_tag.empty() || !flags.test_sessions.empty()) {
    params["test"] = SelectionOf(flags.test_sessions, flags.test_tag, "test");
  }
  if (!settings.init.empty()) params["init"] = InitModel(settings.init);
  if (!settings.init_model.empty() && settings.init_model != "data") {
    params["init"] =
        ObservationModelToJson(ReadModelFile(settings.init_model).sigmas);
  }
  if (!settings.learn.empty()) params["learn"] = settings.learn;
  return params;
}

// The finished job's result for people, as embedded `learn` prints it;
// `start` is the model the job started from.
void PrintResult(const std::string& job, const OnlineLearnSettings& settings,
                 const json& start, bool from_ones, const json& result) {
  std::string start_text = ModelText("start       ", start);
  if (from_ones) {
    start_text.pop_back();  // its "\n"
    start_text += "  (every sigma 1: no --init or --init-model)\n";
  }
  std::cout << "job           " << job << " succeeded, " << settings.method
            << ", " << Human(result.value("iterations", json()))
            << " iterations, "
            << Human(json(result.value("time_per_iteration_s", 0.0) * 1e3))
            << " ms per iteration\n"
            << start_text << ModelText("learned     ", result.at("model"));
  if (result.contains("model_rescaled")) {
    std::string rescaled = ModelText("rescaled    ", result["model_rescaled"]);
    rescaled.pop_back();  // its "\n", after the scale
    std::cout << rescaled << "  (x " << Human(result.value("scale", json()))
              << ", maximum-likelihood scale)\n";
  }
  if (result.contains("train")) {
    std::cout << "train         " << ErrorsLine(result["train"]) << "\n";
  }
  if (result.contains("test")) {
    std::cout << "test          " << ErrorsLine(result["test"]) << "\n";
  }
  if (NoHeading(result, "train") || NoHeading(result, "test")) {
    std::cout << "(the ground truth has no heading: poses are judged on x, y "
                 "only)\n";
  }
}

// Subscribes to the job (the daemon's own id) and shows its progress until
// it ends, as `shown` (qualified by its replica when there are several);
// returns its final job.get. Notifications drive the bar; polling job.get
// is the source of truth.
json FollowJob(client::Client& c, const std::string& job,
               const std::string& shown, const OnlineLearnSettings& settings) {
  ProgressBar bar(settings.iterations, !settings.json, "job " + shown);
  bool done = false;
  IterationLines lines(shown, std::cout);
  c.OnNotification([&](const std::string& method, const json& p) {
    if (p.value("job", "") != job) return;
    if (method == "job.progress") {
      if (settings.json) {
        lines.Progress(p);
        return;
      }
      const int iterations = p.value("iterations", settings.iterations);
      const int iteration = std::min(p.value("iteration", 0) + 1, iterations);
      std::ostringstream status;
      status << "loss " << Human(p.value("loss", json()));
      if (p.contains("train")) {
        status << "  rmse_t " << Human(p["train"].value("rmse_t", json()));
        if (!p["train"].value("rmse_r", json()).is_null()) {
          status << "  rmse_r " << Human(p["train"]["rmse_r"]);
        }
      }
      bar.Update(iteration, status.str());
    } else if (method == "job.done") {
      done = true;
    }
  });
  c.Call("job.subscribe", {{"job", job}});
  // The iterations done before the subscription, from the job's history.
  if (settings.json) lines.Catch(c.Call("job.get", {{"job", job}}));
  json final_job;
  auto last_poll = std::chrono::steady_clock::now();
  for (;;) {
    if (!done) c.Poll(std::chrono::milliseconds(250));
    const auto now = std::chrono::steady_clock::now();
    if (done || now - last_poll > std::chrono::seconds(2)) {
      last_poll = now;
      final_job = c.Call("job.get", {{"job", job}});
      if (Finished(final_job.value("state", ""))) break;
      done = false;
    }
  }
  bar.Finish();
  return final_job;
}

// The job's learned model as a model file (--out).
void WriteJobModel(const std::string& job, const OnlineLearnSettings& settings,
                   const json& result) {
  ModelFile file;
  file.method = settings.method;
  file.sigmas = ObservationModelFromJson(result.at("model"), "job " + job);
  file.rescaled =
      result.contains("model_rescaled")
          ? ObservationModelFromJson(result["model_rescaled"], "job " + job)
          : file.sigmas;
  file.scale = result.value("scale", 1.0);
  WriteModelFile(file, settings.out);
}

}  // namespace

void AddOnlineLearnFlags(CLI::App* cmd, OnlineLearnFlags& flags) {
  cmd->add_option("--addr", flags.addr,
                  "Daemon address for online learning, or replicas "
                  "a:7474,b:7474,... (the one holding the sessions runs the "
                  "job; default SIGMAD_ADDR)");
  cmd->add_option("--timeout", flags.timeout_s,
                  "Online: seconds to wait to connect and for each response")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  AddTlsFlags(cmd, flags.tls);
  cmd->add_option("--train-tag", flags.train_tag,
                  "Online: train on the daemon's sessions with this tag");
  cmd->add_option("--train-sessions", flags.train_sessions,
                  "Online: train on these session ids (a,b,...)");
  cmd->add_option("--test-tag", flags.test_tag,
                  "Online: test on the sessions with this tag");
  cmd->add_option("--test-sessions", flags.test_sessions,
                  "Online: test on these session ids");
  cmd->add_flag("--follow", flags.follow,
                "Online: follow the job's progress until it ends");
}

bool OnlineLearnRequested(const OnlineLearnFlags& flags) {
  return !flags.train_tag.empty() || !flags.train_sessions.empty();
}

int RunLearnOnline(const OnlineLearnFlags& flags,
                   const OnlineLearnSettings& settings) {
  if (!AddressGiven(flags.addr)) {
    throw InvalidArgumentError(
        "--train-tag / --train-sessions learn on a daemon: give --addr or set "
        "SIGMAD_ADDR (or --train FILE to learn here)");
  }
  json params = StartParams(flags, settings);

  // The job runs on the replica holding its train and test sessions.
  Replicas replicas(ConnectionFlags{flags.addr, flags.timeout_s, flags.tls});
  std::vector<json*> selections = {&params["train"]};
  if (params.contains("test")) selections.push_back(&params["test"]);
  const std::string replica = ReplicaOfSelections(replicas, selections);
  client::Client& c = replicas.At(replica);
  const bool from_ones =
      !params.contains("init") && settings.init_model.empty();
  if (settings.init_model == "data") {
    params["init"] = SessionsModel(c, params["train"]);
  } else if (from_ones) {
    WarnOfTheDefaultStart(c, params["train"]);
  }
  const std::string own_job = c.Call("learn.start", params).at("job");
  const std::string job = replicas.Qualify(own_job, replica);
  if (!flags.follow) {
    if (settings.json) {
      PrintJson({{"job", job}});
    } else {
      std::cout << "started job " << job << " (sigmactl jobs --wait " << job
                << " to wait for it)\n";
    }
    return 0;
  }

  json final_job = FollowJob(c, own_job, job, settings);
  final_job["job"] = job;
  const std::string state = final_job.value("state", "");
  if (state != "succeeded") {
    throw InvalidArgumentError(
        "job " + job + " " + state +
        (final_job.contains("error") ? ": " + Human(final_job["error"]) : ""));
  }
  const json& result = final_job.at("result");
  const json start =
      from_ones ? OnesOver(result.at("model")) : params.at("init");
  if (!settings.out.empty()) WriteJobModel(job, settings, result);
  if (settings.json) {
    final_job["start"] = start;
    PrintJson(final_job);
    return 0;
  }
  PrintResult(job, settings, start, from_ones, result);
  if (!settings.out.empty())
    std::cout << "wrote         " << settings.out << "\n";
  return 0;
}

}  // namespace sigmad::cli
