// How sigmactl's help reads: every command's description starts with a
// one-line summary (the only line the command list shows) and ends, after
// its options, with examples to copy.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace sigmad::cli {

// CLI11's formatter, with only the first line of each description in the
// list of subcommands (keep it under 64 characters), and an argument that
// may be given positionally or by name (`solve FILE` or `solve --data
// FILE`) listed once, with the options.
class HelpFormatter : public CLI::Formatter {
 public:
  std::string make_subcommand(const CLI::App* sub) const override;
  std::string make_positionals(const CLI::App* app) const override;
};

// Sets `cmd`'s footer to "Examples:" and one indented command a line.
void AddExamples(CLI::App* cmd, const std::vector<std::string>& examples);

}  // namespace sigmad::cli
