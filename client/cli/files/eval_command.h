// `sigmactl eval`: accuracy of a model on a dataset file (embedded).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace sigmad::cli {

void AddEvalCommand(CLI::App& app, std::function<int()>& run);

}  // namespace sigmad::cli
