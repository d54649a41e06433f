// Terminal detection and colour: colours only on a terminal, never with
// NO_COLOR set or TERM=dumb.
#include "cli/output/terminal.h"

#include <gtest/gtest.h>
#include <pty.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cstdlib>
#include <optional>
#include <string>

namespace sigmad::cli {
namespace {

// Sets an environment variable for one test and restores it after.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value) {
      ::setenv(name, value, 1);
    } else {
      ::unsetenv(name);
    }
  }
  ~ScopedEnv() {
    if (old_) {
      ::setenv(name_, old_->c_str(), 1);
    } else {
      ::unsetenv(name_);
    }
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

// A pseudo-terminal pair, closed at the end.
struct Pty {
  Pty() { EXPECT_EQ(::openpty(&master, &slave, nullptr, nullptr, nullptr), 0); }
  ~Pty() {
    ::close(master);
    ::close(slave);
  }
  int master = -1;
  int slave = -1;
};

TEST(TerminalTest, PaintWrapsOnlyWhenEnabled) {
  EXPECT_EQ(Paint("error:", Colour::kRed, false), "error:");
  EXPECT_EQ(Paint("error:", Colour::kRed, true), "\033[31merror:\033[0m");
  EXPECT_EQ(Paint("ok", Colour::kGreen, true), "\033[32mok\033[0m");
  EXPECT_EQ(Paint("", Colour::kBold, false), "");
}

TEST(TerminalTest, APipeIsNoTerminalAndGetsNoColour) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  ScopedEnv no_color("NO_COLOR", nullptr);
  ScopedEnv term("TERM", "xterm");
  EXPECT_FALSE(IsTerminal(fds[1]));
  EXPECT_FALSE(ColourAllowed(fds[1]));
  EXPECT_EQ(TerminalColumns(fds[1], 77), 77);
  ::close(fds[0]);
  ::close(fds[1]);
}

TEST(TerminalTest, ATerminalGetsColourUnlessNoColorOrDumb) {
  Pty pty;
  EXPECT_TRUE(IsTerminal(pty.slave));
  {
    ScopedEnv no_color("NO_COLOR", nullptr);
    ScopedEnv term("TERM", "xterm-256color");
    EXPECT_TRUE(ColourAllowed(pty.slave));
  }
  {
    // no-color.org: set and not empty.
    ScopedEnv no_color("NO_COLOR", "1");
    ScopedEnv term("TERM", "xterm");
    EXPECT_FALSE(ColourAllowed(pty.slave));
  }
  {
    ScopedEnv no_color("NO_COLOR", "");
    ScopedEnv term("TERM", "xterm");
    EXPECT_TRUE(ColourAllowed(pty.slave));
  }
  {
    ScopedEnv no_color("NO_COLOR", nullptr);
    ScopedEnv term("TERM", "dumb");
    EXPECT_FALSE(ColourAllowed(pty.slave));
  }
}

TEST(TerminalTest, ColumnsOfATerminal) {
  Pty pty;
  winsize size{};
  size.ws_col = 123;
  size.ws_row = 40;
  ASSERT_EQ(::ioctl(pty.slave, TIOCSWINSZ, &size), 0);
  EXPECT_EQ(TerminalColumns(pty.slave), 123);
}

}  // namespace
}  // namespace sigmad::cli
