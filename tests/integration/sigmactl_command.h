// sigmactl run as a user would, for the tests that drive it against real
// daemons: under `timeout` (so no wait is unbounded), without the caller's
// SIGMAD_ADDR and SIGMAD_TOKEN. The including test defines SIGMACTL_PATH.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "run_command.h"

namespace sigmad::testing {

// sigmactl with `args`, at most `seconds` long.
inline CommandResult Sigmactl(const std::string& args, int seconds = 60) {
  return RunCommand("env -u SIGMAD_ADDR -u SIGMAD_TOKEN timeout " +
                    std::to_string(seconds) + " " + std::string(SIGMACTL_PATH) +
                    " " + args);
}

// The last line of `out` as JSON: a command's --json document (discarded,
// is_discarded(), if it is not JSON).
inline nlohmann::json LastJsonLine(const std::string& out) {
  const std::size_t end = out.find_last_not_of('\n');
  const std::size_t begin =
      end == std::string::npos ? std::string::npos : out.rfind('\n', end);
  return nlohmann::json::parse(
      out.substr(begin == std::string::npos ? 0 : begin + 1), nullptr, false);
}

}  // namespace sigmad::testing
