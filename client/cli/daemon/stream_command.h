// `sigmactl stream FILE`: a dataset file into daemon sessions, one session
// per trajectory, one pose per session.update, pipelined.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace sigmad::cli {

void AddStreamCommand(CLI::App& app, std::function<int()>& run);

}  // namespace sigmad::cli
