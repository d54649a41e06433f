// The progress bar's line, and when it draws: only on a terminal, only
// after a second, escapes only with colour.
#include "cli/output/progress_bar.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

namespace sigmad::cli {
namespace {

std::string WithoutEscapes(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\033') {
      while (i < s.size() && s[i] != 'm') ++i;
      continue;
    }
    out += s[i];
  }
  return out;
}

TEST(RenderProgressLineTest, KnownTotal) {
  ProgressLine line{5, 10, "learn fd", "loss 0.5", 1.54, 0};
  const std::string text = RenderProgressLine(line, 80, false);
  EXPECT_EQ(text.find('\033'), std::string::npos) << text;
  EXPECT_EQ(text.front(), '[');
  const std::size_t close = text.find(']');
  ASSERT_NE(close, std::string::npos);
  const std::string bar = text.substr(1, close - 1);
  const auto hashes = std::count(bar.begin(), bar.end(), '#');
  // Half of the bar, rounded down.
  EXPECT_EQ(hashes, static_cast<long>(bar.size()) / 2) << text;
  EXPECT_EQ(std::count(bar.begin(), bar.end(), '.') + hashes,
            static_cast<long>(bar.size()));
  EXPECT_NE(text.find("] 5/10 learn fd 1.5 s  loss 0.5"), std::string::npos)
      << text;
  EXPECT_LE(text.size(), 79u);
}

TEST(RenderProgressLineTest, ColourOnlyPaintsTheSameLine) {
  ProgressLine line{3, 4, "stream", "12 updates", 2.0, 0};
  const std::string plain = RenderProgressLine(line, 80, false);
  const std::string painted = RenderProgressLine(line, 80, true);
  EXPECT_NE(painted.find("\033[32m"), std::string::npos) << painted;
  EXPECT_EQ(WithoutEscapes(painted), plain);
}

TEST(RenderProgressLineTest, NeverWiderThanTheTerminal) {
  ProgressLine line{1, 1000, "reproduce", std::string(200, 's'), 75.0, 0};
  for (int columns : {200, 80, 40, 20, 5, 1}) {
    const std::string plain = RenderProgressLine(line, columns, false);
    EXPECT_LE(plain.size(), static_cast<std::size_t>(std::max(columns - 1, 1)))
        << columns << ": " << plain;
    EXPECT_LE(WithoutEscapes(RenderProgressLine(line, columns, true)).size(),
              static_cast<std::size_t>(std::max(columns - 1, 1)));
  }
  EXPECT_NE(RenderProgressLine(line, 200, false).find("1 min 15 s"),
            std::string::npos);
}

TEST(RenderProgressLineTest, UnknownTotalSpins) {
  ProgressLine line{0, 0, "eval", "20 trajectories", 3.0, 0};
  std::string seen;
  for (int tick = 0; tick < 4; ++tick) {
    line.tick = tick;
    const std::string text = RenderProgressLine(line, 80, true);
    EXPECT_EQ(text.find('['), std::string::npos) << text;
    EXPECT_EQ(text.find('\033'), std::string::npos) << text;
    EXPECT_NE(text.find(" eval 3.0 s  20 trajectories"), std::string::npos)
        << text;
    seen += text.front();
  }
  EXPECT_EQ(seen, "|/-\\");
}

TEST(RenderProgressLineTest, DoneIsClampedToTheTotal) {
  ProgressLine line{12, 10, "", "", 0.0, 0};
  EXPECT_NE(RenderProgressLine(line, 80, false).find("10/10"),
            std::string::npos);
  line.done = -3;
  EXPECT_NE(RenderProgressLine(line, 80, false).find("0/10"),
            std::string::npos);
}

// Points stderr at `fd` for a scope.
class StderrTo {
 public:
  explicit StderrTo(int fd) : saved_(::dup(STDERR_FILENO)) {
    std::fflush(stderr);
    ::dup2(fd, STDERR_FILENO);
  }
  ~StderrTo() {
    std::fflush(stderr);
    ::dup2(saved_, STDERR_FILENO);
    ::close(saved_);
  }

 private:
  int saved_;
};

std::string Drain(int fd) {
  std::string out;
  char buffer[4096];
  pollfd p{fd, POLLIN, 0};
  while (::poll(&p, 1, 50) > 0) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n <= 0) break;
    out.append(buffer, static_cast<std::size_t>(n));
  }
  return out;
}

TEST(ProgressBarTest, SilentWhenStderrIsNotATerminal) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  {
    StderrTo redirect(fds[1]);
    ProgressBar bar(10, true, "test");
    EXPECT_FALSE(bar.active());
    bar.Update(5, "half");
    std::this_thread::sleep_for(ProgressBar::kDelay +
                                std::chrono::milliseconds(300));
    bar.Finish();
  }
  ::close(fds[1]);
  EXPECT_EQ(Drain(fds[0]), "");
  ::close(fds[0]);
}

class ProgressBarOnATerminal : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(::openpty(&master_, &slave_, nullptr, nullptr, nullptr), 0);
    if (const char* v = std::getenv("NO_COLOR")) no_color_ = v;
    if (const char* v = std::getenv("TERM")) term_ = v;
    ::unsetenv("NO_COLOR");
    ::setenv("TERM", "xterm", 1);
  }
  void TearDown() override {
    if (!no_color_.empty()) ::setenv("NO_COLOR", no_color_.c_str(), 1);
    if (term_.empty()) {
      ::unsetenv("TERM");
    } else {
      ::setenv("TERM", term_.c_str(), 1);
    }
    ::close(master_);
    ::close(slave_);
  }
  int master_ = -1;
  int slave_ = -1;
  std::string no_color_;
  std::string term_;
};

TEST_F(ProgressBarOnATerminal, DrawsAfterASecondAndEndsTheLine) {
  {
    StderrTo redirect(slave_);
    ProgressBar bar(10, true, "test");
    EXPECT_TRUE(bar.active());
    bar.Update(4, "working");
    std::this_thread::sleep_for(ProgressBar::kDelay +
                                std::chrono::milliseconds(400));
    bar.Update(10, "done");
    bar.Finish();
    bar.Finish();  // idempotent
  }
  const std::string out = Drain(master_);
  EXPECT_NE(out.find("4/10 test"), std::string::npos) << out;
  EXPECT_NE(out.find("10/10 test"), std::string::npos) << out;
  EXPECT_NE(out.find("\033[32m"), std::string::npos) << out;  // colour
  EXPECT_EQ(out.front(), '\r');
  EXPECT_EQ(out.back(), '\n');
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1);
}

TEST_F(ProgressBarOnATerminal, ShortWorkDrawsNothing) {
  {
    StderrTo redirect(slave_);
    ProgressBar bar(10, true, "test");
    bar.Update(10, "done");
  }
  EXPECT_EQ(Drain(master_), "");
}

TEST_F(ProgressBarOnATerminal, NoColorKeepsTheBarWithoutEscapes) {
  ::setenv("NO_COLOR", "1", 1);
  {
    StderrTo redirect(slave_);
    ProgressBar bar(0, true, "spin");
    std::this_thread::sleep_for(ProgressBar::kDelay +
                                std::chrono::milliseconds(300));
  }
  ::unsetenv("NO_COLOR");
  const std::string out = Drain(master_);
  EXPECT_NE(out.find(" spin "), std::string::npos) << out;
  EXPECT_EQ(out.find('\033'), std::string::npos) << out;
}

TEST_F(ProgressBarOnATerminal, DisabledDrawsNothing) {
  {
    StderrTo redirect(slave_);
    ProgressBar bar(10, false, "json");
    EXPECT_FALSE(bar.active());
    std::this_thread::sleep_for(ProgressBar::kDelay +
                                std::chrono::milliseconds(300));
  }
  EXPECT_EQ(Drain(master_), "");
}

}  // namespace
}  // namespace sigmad::cli
