#include "cli/output/progress_bar.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iomanip>
#include <sstream>

#include "cli/output/terminal.h"

namespace sigmad::cli {
namespace {

constexpr int kMaxBarWidth = 24;
constexpr int kMinBarWidth = 10;
// Columns the bar leaves for the status before it narrows.
constexpr int kStatusRoom = 36;

std::string Elapsed(double seconds) {
  std::ostringstream out;
  if (seconds < 60) {
    out << std::fixed << std::setprecision(1) << seconds << " s";
  } else {
    const int whole = static_cast<int>(seconds);
    out << whole / 60 << " min " << std::setw(2) << std::setfill('0')
        << whole % 60 << " s";
  }
  return out.str();
}

}  // namespace

std::string RenderProgressLine(const ProgressLine& line, int columns,
                               bool colour) {
  const std::size_t room = static_cast<std::size_t>(std::max(columns - 1, 1));
  const std::string label = line.label.empty() ? "" : " " + line.label;
  const std::string time = " " + Elapsed(line.elapsed_s);
  std::string plain;  // the bar or spinner and the count
  std::string painted;
  if (line.total > 0) {
    const int done = std::clamp(line.done, 0, line.total);
    const std::string count =
        " " + std::to_string(done) + "/" + std::to_string(line.total);
    const int spare =
        static_cast<int>(room) - 2 -
        static_cast<int>(count.size() + label.size() + time.size()) -
        kStatusRoom;
    const int width = std::clamp(spare, kMinBarWidth, kMaxBarWidth);
    const int filled =
        static_cast<int>(static_cast<long long>(done) * width / line.total);
    const std::string hashes(static_cast<std::size_t>(filled), '#');
    const std::string dots(static_cast<std::size_t>(width - filled), '.');
    plain = "[" + hashes + dots + "]" + count;
    painted = "[" + Paint(hashes, Colour::kGreen, colour) + dots + "]" + count;
  } else {
    static constexpr char kSpinner[] = {'|', '/', '-', '\\'};
    plain = painted = std::string(1, kSpinner[((line.tick % 4) + 4) % 4]);
  }
  const std::size_t used = plain.size() + label.size() + time.size();
  std::string status;
  if (!line.status.empty() && used + 2 < room) {
    status = "  " + line.status.substr(0, room - used - 2);
  }
  const std::string rest = label + time + status;
  // Too narrow even for the fixed parts: cut the plain form, never wrap.
  if (plain.size() + rest.size() > room) return (plain + rest).substr(0, room);
  return (colour ? painted : plain) + rest;
}

ProgressBar::ProgressBar(int total, bool enabled, std::string label)
    : active_(enabled && IsTerminal(STDERR_FILENO)),
      colour_(active_ && ColourAllowed(STDERR_FILENO)),
      start_(std::chrono::steady_clock::now()) {
  line_.total = total;
  line_.label = std::move(label);
  if (active_) thread_ = std::thread([this] { Run(); });
}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Update(int done, const std::string& status) {
  std::lock_guard lock(mutex_);
  line_.done = done;
  if (!status.empty()) line_.status = status;
}

void ProgressBar::SetTotal(int total) {
  std::lock_guard lock(mutex_);
  line_.total = total;
}

void ProgressBar::SetStatus(const std::string& status) {
  std::lock_guard lock(mutex_);
  line_.status = status;
}

void ProgressBar::Finish() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
  std::lock_guard lock(mutex_);
  if (drawn_) {
    Draw(true);
    std::fputc('\n', stderr);
    std::fflush(stderr);
  }
}

void ProgressBar::Run() {
  std::unique_lock lock(mutex_);
  while (!stop_) {
    wake_.wait_for(lock, kRedraw, [this] { return stop_; });
    if (stop_) break;
    if (std::chrono::steady_clock::now() - start_ >= kDelay) Draw(false);
  }
}

void ProgressBar::Draw(bool final) {
  line_.elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_)
          .count();
  if (!final) ++line_.tick;
  const int columns = TerminalColumns(STDERR_FILENO);
  std::string out = "\r" + RenderProgressLine(line_, columns, colour_);
  // Spaces over the rest of a longer previous line: no erase escape needed.
  const std::size_t visible = RenderProgressLine(line_, columns, false).size();
  if (visible < last_width_) out.append(last_width_ - visible, ' ');
  last_width_ = visible;
  std::fwrite(out.data(), 1, out.size(), stderr);
  std::fflush(stderr);
  drawn_ = true;
}

}  // namespace sigmad::cli
