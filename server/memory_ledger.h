// The heap bytes the sessions hold, summed, against the daemon's memory
// limits (--max-session-bytes, --max-memory-bytes). Each session reports
// the changes of its own figure (Session::memory_bytes); requests that
// would grow a session are checked first, so a daemon near its limit
// refuses them with -32004 instead of being killed for lack of memory.
#pragma once

#include <atomic>
#include <cstddef>
#include <string>

namespace sigmad::server {

struct MemoryLimits {
  std::size_t max_session_bytes = 0;  // one session's; 0: no limit
  std::size_t max_total_bytes = 0;    // all sessions' together; 0: no limit
};

class MemoryLedger {
 public:
  explicit MemoryLedger(MemoryLimits limits) : limits_(limits) {}

  // Throws LimitError (data: {"limit", "max", "bytes"}) when session
  // `session`, holding `held` bytes, would pass a limit by growing `more`.
  // Concurrent requests of different sessions are checked against the same
  // total, so together they may pass max_total_bytes by their own growth.
  void CheckGrowth(const std::string& session, std::size_t held,
                   std::size_t more) const;
  // A session's figure went from `before` to `after` bytes.
  void Change(std::size_t before, std::size_t after);
  std::size_t total() const { return total_.load(std::memory_order_relaxed); }
  const MemoryLimits& limits() const { return limits_; }

 private:
  const MemoryLimits limits_;
  std::atomic<std::size_t> total_{0};
};

}  // namespace sigmad::server
