// The latencies of the recent session updates (per smoother update, in
// microseconds), for server.stats' update_us percentiles. Any thread.
#pragma once

#include <cstddef>
#include <mutex>
#include <nlohmann/json.hpp>
#include <vector>

namespace sigmad::server {

class LatencyWindow {
 public:
  void Add(double us);
  // {"p50", "p99", "max"}; every figure null before the first update (the
  // same members).
  nlohmann::json Percentiles() const;

 private:
  static constexpr std::size_t kCapacity = 10000;
  mutable std::mutex mutex_;
  std::vector<double> samples_;
  std::size_t next_ = 0;
};

}  // namespace sigmad::server
