// sigmactl: the sigmad command-line client.
#include <CLI/CLI.hpp>
#include <exception>
#include <functional>
#include <iostream>

#include "cli/eval_command.h"
#include "cli/generate_command.h"
#include "cli/learn_command.h"
#include "cli/load_command.h"
#include "cli/online_commands.h"
#include "cli/plot_command.h"
#include "cli/reproduce_command.h"
#include "cli/solve_command.h"
#include "cli/stream_command.h"
#include "sigmad/error.h"

int main(int argc, char** argv) {
  CLI::App app(
      "sigmactl: learn the noise covariances of factor-graph estimators.\n"
      "Embedded commands work on files, no daemon needed; online ones talk\n"
      "to sigmad at --addr (or SIGMAD_ADDR, default 127.0.0.1:7474) with the\n"
      "token in SIGMAD_TOKEN.");
  app.require_subcommand(1);
  app.set_version_flag("--version", "sigmactl 0.1.0");

  std::function<int()> run;
  sigmad::cli::AddGenerateCommand(app, run);
  sigmad::cli::AddSolveCommand(app, run);
  sigmad::cli::AddLearnCommand(app, run);
  sigmad::cli::AddEvalCommand(app, run);
  sigmad::cli::AddReproduceCommand(app, run);
  sigmad::cli::AddPlotCommand(app, run);
  sigmad::cli::AddOnlineCommands(app, run);
  sigmad::cli::AddStreamCommand(app, run);
  sigmad::cli::AddLoadCommand(app, run);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return run ? run() : 0;
  } catch (const sigmad::Error& e) {
    std::cerr << "sigmactl: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "sigmactl: error: " << e.what() << "\n";
    return 1;
  }
}
