// `sigmactl learn`: learn sigmas from a training dataset file (embedded).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace sigmad::cli {

void AddLearnCommand(CLI::App& app, std::function<int()>& run);

}  // namespace sigmad::cli
