#include "methods/latency_window.h"

#include <algorithm>
#include <cmath>

namespace sigmad::server {

void LatencyWindow::Add(double us) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (samples_.size() < kCapacity) {
    samples_.push_back(us);
  } else {
    samples_[next_] = us;
  }
  next_ = (next_ + 1) % kCapacity;
}

nlohmann::json LatencyWindow::Percentiles() const {
  std::vector<double> sorted;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    sorted = samples_;
  }
  if (sorted.empty()) {
    return {{"p50", nullptr}, {"p99", nullptr}, {"max", nullptr}};
  }
  std::sort(sorted.begin(), sorted.end());
  auto at = [&](double q) {
    const std::size_t i = static_cast<std::size_t>(
        std::ceil(q * static_cast<double>(sorted.size())));
    return sorted[std::min(sorted.size() - 1, i == 0 ? 0 : i - 1)];
  };
  return {{"p50", at(0.5)}, {"p99", at(0.99)}, {"max", sorted.back()}};
}

}  // namespace sigmad::server
