// `sigmactl generate`: nav2d datasets to a file.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace sigmad::cli {

// Adds the subcommand; `run` is set to its action when it is chosen.
void AddGenerateCommand(CLI::App& app, std::function<int()>& run);

}  // namespace sigmad::cli
