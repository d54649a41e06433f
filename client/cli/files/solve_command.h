// `sigmactl solve`: optimize a dataset or pose-graph file, report accuracy.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace sigmad::cli {

void AddSolveCommand(CLI::App& app, std::function<int()>& run);

}  // namespace sigmad::cli
