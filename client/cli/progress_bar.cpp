#include "cli/progress_bar.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace sigmad::cli {

ProgressBar::ProgressBar(int total, bool enabled)
    : total_(std::max(total, 1)), enabled_(enabled && isatty(2) == 1) {}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Update(int done, const std::string& status) {
  if (!enabled_) return;
  constexpr int kWidth = 30;
  const int filled = std::clamp(done * kWidth / total_, 0, kWidth);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "\r[%s] %d/%d %s\033[K", bar.c_str(), done, total_,
               status.c_str());
  std::fflush(stderr);
}

void ProgressBar::Finish() {
  if (enabled_ && !finished_) std::fprintf(stderr, "\n");
  finished_ = true;
}

}  // namespace sigmad::cli
