// sigmactl: the sigmad command-line client.
#include <CLI/CLI.hpp>
#include <exception>
#include <functional>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/daemon/online_commands.h"
#include "cli/daemon/session_commands.h"
#include "cli/daemon/stream_command.h"
#include "cli/files/eval_command.h"
#include "cli/files/generate_command.h"
#include "cli/files/import_command.h"
#include "cli/files/learn_command.h"
#include "cli/files/solve_command.h"
#include "cli/load/load_command.h"
#include "cli/output/help_text.h"
#include "cli/output/terminal.h"
#include "cli/plot/plot_command.h"
#include "cli/reproduce/reproduce_command.h"
#include "sigmad/error.h"

namespace {

// True if the command that ran asked for machine output (--json, or
// --format json).
bool JsonRequested(const CLI::App& app) {
  for (const CLI::App* sub : app.get_subcommands()) {
    const CLI::Option* json = sub->get_option_no_throw("--json");
    if (json != nullptr && json->count() > 0) return true;
    const CLI::Option* format = sub->get_option_no_throw("--format");
    if (format != nullptr && format->count() > 0 &&
        format->as<std::string>() == "json") {
      return true;
    }
    if (JsonRequested(*sub)) return true;
  }
  return false;
}

// "sigmactl: error: WHAT", "error:" red on a terminal unless --json.
std::string ErrorLine(const CLI::App& app, const std::string& what) {
  const bool colour = !JsonRequested(app) && sigmad::cli::ColourAllowed(2);
  return "sigmactl: " +
         sigmad::cli::Paint("error:", sigmad::cli::Colour::kRed, colour) + " " +
         what + "\n";
}

int Fail(const CLI::App& app, const char* what) {
  std::cerr << ErrorLine(app, what);
  return 1;
}

// The innermost command given ("sigmactl", "sigmactl plot trajectory").
std::string CommandName(const CLI::App& app) {
  std::string name = "sigmactl";
  const CLI::App* at = &app;
  while (true) {
    const std::vector<CLI::App*> given = at->get_subcommands();
    if (given.empty()) return name;
    at = given.front();
    name += " " + at->get_name();
  }
}

// A usage error (an unknown option, a missing or bad value): CLI11's
// message as every other error reads, and where the options are listed.
// The exit code stays CLI11's (`sigmactl --help` lists them).
std::string UsageError(const CLI::App* app, const CLI::Error& e) {
  std::string what = e.what();
  // No command, but words: CLI11 says "A subcommand is required".
  const std::vector<std::string> words = app->remaining();
  if (app->get_subcommands().empty() && !words.empty()) {
    what = std::string(words.front().rfind('-', 0) == 0 ? "unknown option"
                                                        : "unknown command") +
           " '" + words.front() + "'";
  }
  return ErrorLine(*app, what) + "Run '" + CommandName(*app) +
         " --help' for its options.\n";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(
      "sigmactl: learn the noise covariances of factor-graph estimators.\n"
      "Embedded commands work on files, no daemon needed; online ones talk\n"
      "to sigmad at --addr (or SIGMAD_ADDR, default 127.0.0.1:7474) with the\n"
      "token in SIGMAD_TOKEN. --addr a:7474,b:7474,... names several\n"
      "daemons (replicas of one tier): a new session goes to the replica its\n"
      "first tag hashes to (rendezvous hashing over the addresses), --tag\n"
      "selections ask every replica, and ids are written ID@HOST:PORT.\n"
      "Every command takes --help; results go to stdout, for people or with\n"
      "--json as JSON; progress bars and colours appear only on a terminal\n"
      "(NO_COLOR turns colours off). Errors go to stderr as\n"
      "'sigmactl: error: ...'; the exit status is 0 on success, 1 on an\n"
      "error, and on a usage error CLI11's code: 105 a bad value, 106 a\n"
      "missing option, 109 an unknown option or argument (others 100-127).",
      "sigmactl");
  // Before the subcommands, which copy them.
  app.formatter(std::make_shared<sigmad::cli::HelpFormatter>());
  app.failure_message(UsageError);
  app.require_subcommand(1);
  sigmad::cli::AddExamples(
      &app, {"sigmactl generate --preset d1 -n 5 -t 100 --seed 1 --out "
             "train.json",
             "sigmactl learn --train train.json --method ift --json",
             "sigmactl solve --help"});
  app.set_version_flag("--version", "sigmactl 0.1.0");

  std::function<int()> run;
  sigmad::cli::AddGenerateCommand(app, run);
  sigmad::cli::AddImportCommand(app, run);
  sigmad::cli::AddSolveCommand(app, run);
  sigmad::cli::AddLearnCommand(app, run);
  sigmad::cli::AddEvalCommand(app, run);
  sigmad::cli::AddReproduceCommand(app, run);
  sigmad::cli::AddPlotCommand(app, run);
  sigmad::cli::AddOnlineCommands(app, run);
  sigmad::cli::AddSessionCommands(app, run);
  sigmad::cli::AddStreamCommand(app, run);
  sigmad::cli::AddLoadCommand(app, run);
  for (CLI::App* sub : app.get_subcommands({})) {
    const std::string& name = sub->get_name();
    const bool online = name == "ping" || name == "sessions" ||
                        name == "estimate" || name == "set-model" ||
                        name == "close" || name == "gradient" ||
                        name == "jobs" || name == "model" || name == "stats" ||
                        name == "stream" || name == "load";
    sub->group(online ? "Commands on a daemon" : "Commands on files");
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return run ? run() : 0;
  } catch (const sigmad::Error& e) {
    return Fail(app, e.what());
  } catch (const std::exception& e) {
    return Fail(app, e.what());
  }
}
