// `sigmactl import plaza`: a recorded robot run into a dataset file.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace sigmad::cli {

// Adds the subcommand; `run` is set to its action when it is chosen.
void AddImportCommand(CLI::App& app, std::function<int()>& run);

}  // namespace sigmad::cli
