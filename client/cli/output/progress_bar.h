// A one-line progress bar on stderr for work that may take more than a
// second. It draws only when enabled (callers pass false for --json) and
// stderr is a terminal, and only once the work has run for a second, so
// short commands and scripts, pipes and logs never see it. A background
// thread redraws it ten times a second; Update() only records the state, is
// cheap and may be called from any thread. With an unknown total it shows a
// spinner and the elapsed time. Colour (the filled part green) only where
// ColourAllowed(stderr).
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

namespace sigmad::cli {

// What one drawing shows.
struct ProgressLine {
  int done = 0;
  int total = 0;       // <= 0: unknown, a spinner
  std::string label;   // what runs, e.g. "learn"
  std::string status;  // the latest figures
  double elapsed_s = 0.0;
  int tick = 0;  // spinner phase
};

// The line as drawn, at most `columns` - 1 visible characters (a full line
// would wrap on some terminals and break the redraw); escapes only when
// `colour`.
std::string RenderProgressLine(const ProgressLine& line, int columns,
                               bool colour);

class ProgressBar {
 public:
  // Work after which the bar appears.
  static constexpr std::chrono::milliseconds kDelay{1000};
  static constexpr std::chrono::milliseconds kRedraw{100};

  // `enabled` is further limited to stderr being a terminal. `total` <= 0:
  // unknown.
  ProgressBar(int total, bool enabled, std::string label = {});
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void Update(int done, const std::string& status = {});
  void SetTotal(int total);
  void SetStatus(const std::string& status);
  // Draws the final state and ends the line if the bar was ever drawn;
  // idempotent, and the destructor calls it.
  void Finish();

  // True if the bar may draw (enabled and stderr a terminal).
  bool active() const { return active_; }

 private:
  void Run();
  void Draw(bool final);  // with mutex_ held

  const bool active_;
  const bool colour_;
  const std::chrono::steady_clock::time_point start_;
  std::mutex mutex_;
  std::condition_variable wake_;
  ProgressLine line_;
  bool stop_ = false;
  bool drawn_ = false;
  std::size_t last_width_ = 0;
  std::thread thread_;
};

}  // namespace sigmad::cli
