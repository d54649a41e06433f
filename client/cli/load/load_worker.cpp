#include "cli/load/load_worker.h"

#include <algorithm>
#include <optional>
#include <thread>

namespace sigmad::cli {
namespace {

using Clock = LoadClock;

// Open loop: requests in flight on one connection beyond which it waits.
constexpr std::size_t kMaxOpenInFlight = 100000;
// After the duration limit, how long answers still in flight are awaited.
constexpr auto kDrainGrace = std::chrono::seconds(2);

}  // namespace

LoadWorker::LoadWorker(client::Client client, std::vector<LoadRequest> requests,
                       LoadPace pace, int index,
                       std::atomic<std::uint64_t>& sent)
    : client_(std::move(client)),
      requests_(std::move(requests)),
      pace_(pace),
      index_(index),
      sent_(sent) {
  // The answers' ids are all it reads of them.
  client_.set_skip_results(true);
  result_.latencies_ms.reserve(requests_.size());
}

WorkerResult LoadWorker::Run(Clock::time_point start, Clock::time_point limit) {
  try {
    Loop(start, limit);
  } catch (const std::exception& e) {
    // The connection is gone: what was in flight is lost.
    Error(e.what());
    result_.errors += pending_.size();
    pending_.clear();
  }
  return std::move(result_);
}

Clock::time_point LoadWorker::Intended(Clock::time_point start,
                                       std::size_t i) const {
  const double seconds =
      (static_cast<double>(i) * pace_.connections + index_) / pace_.rate;
  return start + std::chrono::duration_cast<Clock::duration>(
                     std::chrono::duration<double>(seconds));
}

void LoadWorker::SendNext(Clock::time_point intended) {
  if (pending_.empty()) last_progress_ = Clock::now();
  const LoadRequest& r = requests_[next_++];
  const std::uint64_t id =
      client_.SendSerialized("session.update", r.params_json);
  pending_.emplace(id, InFlight{intended, r.factors, r.session, r.step});
  sent_.fetch_add(1, std::memory_order_relaxed);
}

void LoadWorker::Error(const std::string& message) {
  ++result_.errors;
  if (result_.first_error.empty()) result_.first_error = message;
}

void LoadWorker::Record(const client::Response& r) {
  const auto it = pending_.find(r.id);
  if (it == pending_.end()) return;
  const Clock::time_point now = Clock::now();
  result_.last_response = now;
  if (r.error) {
    Error(r.error->what());
  } else {
    const InFlight& sent = it->second;
    ++result_.requests;
    result_.factors += sent.factors;
    result_.latencies_ms.push_back(
        std::chrono::duration<double, std::milli>(now - sent.intended).count());
    int& acknowledged = result_.acknowledged[sent.session];
    acknowledged = std::max(acknowledged, sent.step + 1);
  }
  pending_.erase(it);
}

void LoadWorker::Loop(Clock::time_point start, Clock::time_point limit) {
  const bool open = pace_.rate > 0;
  const std::size_t window = static_cast<std::size_t>(pace_.pipeline);
  last_progress_ = Clock::now();
  for (;;) {
    const Clock::time_point now = Clock::now();
    const bool stopped = now >= limit;
    if (stopped && next_ < requests_.size()) result_.time_limited = true;
    if (!stopped && next_ < requests_.size()) {
      if (open) {
        const Clock::time_point due = Intended(start, next_);
        if (now >= due && pending_.size() < kMaxOpenInFlight) {
          SendNext(due);
          continue;
        }
      } else if (pending_.size() < window) {
        SendNext(now);
        continue;
      }
    }
    if (pending_.empty()) {
      if (stopped || next_ >= requests_.size()) return;
    }
    Clock::time_point until = last_progress_ + client_.timeout();
    if (stopped) until = std::min(until, limit + kDrainGrace);
    if (open && !stopped && next_ < requests_.size()) {
      until = std::min(until, Intended(start, next_));
    }
    if (pending_.empty()) {
      std::this_thread::sleep_until(std::min(until, limit));
      continue;
    }
    std::optional<client::Response> r =
        client_.ReceiveAnyUntil(std::min(until, limit + kDrainGrace));
    if (r) {
      Record(*r);
      last_progress_ = Clock::now();
      continue;
    }
    const Clock::time_point after = Clock::now();
    if (after >= limit + kDrainGrace) {
      // Unanswered at the end: lost, not late.
      result_.time_limited = true;
      Error(std::to_string(pending_.size()) +
            " requests unanswered at the duration limit");
      result_.errors += pending_.size() - 1;
      pending_.clear();
      return;
    }
    if (after >= last_progress_ + client_.timeout()) {
      throw client::ClientError::Transport(
          "no response within the timeout on connection " +
          std::to_string(index_));
    }
  }
}

}  // namespace sigmad::cli
