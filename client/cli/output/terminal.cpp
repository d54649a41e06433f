#include "cli/output/terminal.h"

#include <sys/ioctl.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>

namespace sigmad::cli {
namespace {

bool EnvironmentSet(const char* name) {
  const char* value = std::getenv(name);
  return value != nullptr && *value != '\0';
}

}  // namespace

bool IsTerminal(int fd) { return ::isatty(fd) == 1; }

bool ColourAllowed(int fd) {
  if (!IsTerminal(fd) || EnvironmentSet("NO_COLOR")) return false;
  const char* term = std::getenv("TERM");
  return term == nullptr || std::strcmp(term, "dumb") != 0;
}

int TerminalColumns(int fd, int fallback) {
  winsize size{};
  if (::ioctl(fd, TIOCGWINSZ, &size) == 0 && size.ws_col > 0) {
    return size.ws_col;
  }
  return fallback;
}

std::string Paint(std::string_view text, Colour colour, bool enabled) {
  if (!enabled) return std::string(text);
  const char* code = "";
  switch (colour) {
    case Colour::kRed:
      code = "\033[31m";
      break;
    case Colour::kGreen:
      code = "\033[32m";
      break;
    case Colour::kYellow:
      code = "\033[33m";
      break;
    case Colour::kBold:
      code = "\033[1m";
      break;
  }
  std::string out(code);
  out.append(text);
  out.append("\033[0m");
  return out;
}

}  // namespace sigmad::cli
