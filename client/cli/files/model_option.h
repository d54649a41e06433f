// The model file option every command that reads one takes: --model FILE,
// with --model-file, its older name, as an alias (the same option).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace sigmad::cli {

// Adds --model,--model-file to `cmd`, read into `file`; returns the option
// for the caller's checks and defaults.
CLI::Option* AddModelOption(CLI::App* cmd, std::string& file,
                            const std::string& description);

}  // namespace sigmad::cli
