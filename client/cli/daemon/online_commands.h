// Online subcommands that map to one or a few daemon methods: ping,
// sessions, gradient, jobs, model, stats (DESIGN.md §8).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace sigmad::cli {

void AddOnlineCommands(CLI::App& app, std::function<int()>& run);

}  // namespace sigmad::cli
