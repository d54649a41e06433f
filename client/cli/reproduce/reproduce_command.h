// `sigmactl reproduce`: the paper's experiment (Qadri & Kaess, Table I and
// Figs. 2-3) on d1 and d2, every method side by side, embedded.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace sigmad::cli {

void AddReproduceCommand(CLI::App& app, std::function<int()>& run);

}  // namespace sigmad::cli
