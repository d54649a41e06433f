// `sigmactl plot`: SVG figures from files — a trajectory with its ground
// truth, estimates and gps, or the convergence of training runs.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace sigmad::cli {

void AddPlotCommand(CLI::App& app, std::function<int()>& run);

}  // namespace sigmad::cli
