#include "memory_ledger.h"

#include <nlohmann/json.hpp>

#include "limit_error.h"

namespace sigmad::server {

void MemoryLedger::CheckGrowth(const std::string& session, std::size_t held,
                               std::size_t more) const {
  const std::size_t own = held + more;
  const std::size_t max_own = limits_.max_session_bytes;
  if (max_own != 0 && own > max_own) {
    throw LimitError(
        (session.empty() ? std::string("the new session")
                         : "session " + session) +
            " would hold " + std::to_string(own) +
            " bytes, over --max-session-bytes (" + std::to_string(max_own) +
            "); continue in a new session, or start sigmad with a larger "
            "--max-session-bytes",
        {{"limit", "max_session_bytes"}, {"max", max_own}, {"bytes", own}});
  }
  const std::size_t all = total() + more;
  const std::size_t max_all = limits_.max_total_bytes;
  if (max_all != 0 && all > max_all) {
    throw LimitError(
        "the sessions would hold " + std::to_string(all) +
            " bytes together, over --max-memory-bytes (" +
            std::to_string(max_all) +
            "); close sessions with session.close, or start sigmad with a "
            "larger --max-memory-bytes",
        {{"limit", "max_memory_bytes"}, {"max", max_all}, {"bytes", all}});
  }
}

void MemoryLedger::Change(std::size_t before, std::size_t after) {
  if (after >= before) {
    total_.fetch_add(after - before, std::memory_order_relaxed);
  } else {
    total_.fetch_sub(before - after, std::memory_order_relaxed);
  }
}

}  // namespace sigmad::server
