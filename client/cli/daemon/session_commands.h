// Subcommands on a daemon's sessions: estimate (poses and their marginal
// covariances), set-model (apply a model file, e.g. a learned one) and
// close.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace sigmad::cli {

void AddSessionCommands(CLI::App& app, std::function<int()>& run);

}  // namespace sigmad::cli
