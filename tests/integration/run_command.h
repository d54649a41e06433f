// Runs a shell command as a user would and collects what it printed; shared
// by the integration tests that drive the real binaries.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace sigmad::testing {

struct CommandResult {
  int status = -1;  // exit status; -1 when it did not exit normally
  std::string out;  // stdout and stderr
};

// `command` runs under /bin/sh with stderr folded into stdout.
inline CommandResult RunCommand(const std::string& command) {
  CommandResult run;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return run;
  std::array<char, 4096> buffer;
  std::size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) {
    run.out.append(buffer.data(), n);
  }
  const int status = pclose(pipe);
  run.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

}  // namespace sigmad::testing
