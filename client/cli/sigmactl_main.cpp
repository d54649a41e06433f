// sigmactl: the sigmad command-line client.
#include <CLI/CLI.hpp>
#include <exception>
#include <functional>
#include <iostream>

#include "cli/eval_command.h"
#include "cli/generate_command.h"
#include "cli/learn_command.h"
#include "cli/reproduce_command.h"
#include "cli/solve_command.h"
#include "sigmad/error.h"

int main(int argc, char** argv) {
  CLI::App app(
      "sigmactl: learn the noise covariances of factor-graph estimators.\n"
      "Embedded commands work on files, no daemon needed.");
  app.require_subcommand(1);
  app.set_version_flag("--version", "sigmactl 0.1.0");

  std::function<int()> run;
  sigmad::cli::AddGenerateCommand(app, run);
  sigmad::cli::AddSolveCommand(app, run);
  sigmad::cli::AddLearnCommand(app, run);
  sigmad::cli::AddEvalCommand(app, run);
  sigmad::cli::AddReproduceCommand(app, run);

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
