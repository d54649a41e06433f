#include "group_commit.h"

#include <algorithm>
#include <exception>
#include <utility>

namespace sigmad::server {

GroupCommitter::GroupCommitter(std::function<bool(std::uint64_t)> sync)
    : sync_(std::move(sync)), thread_([this] { Loop(); }) {}

GroupCommitter::~GroupCommitter() { Stop(); }

void GroupCommitter::Stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void GroupCommitter::Enqueue(std::uint64_t lsn, AckCallback ack) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!stop_) {
      queue_.push_back({lsn, std::move(ack)});
      wake_.notify_one();
      return;
    }
  }
  std::vector<Pending> alone;
  alone.push_back({lsn, std::move(ack)});
  Commit(alone);
}

GroupCommitStats GroupCommitter::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

void GroupCommitter::Loop() {
  for (;;) {
    std::vector<Pending> round;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, nothing left
      round.swap(queue_);
    }
    const std::size_t acks = round.size();
    const bool synced = Commit(round);
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.rounds;
    stats_.syncs += synced ? 1 : 0;
    stats_.acks += acks;
  }
}

bool GroupCommitter::Commit(std::vector<Pending>& round) {
  std::uint64_t last = 0;
  for (const Pending& p : round) last = std::max(last, p.lsn);
  std::exception_ptr failure;
  bool synced = false;
  try {
    synced = sync_(last);
  } catch (...) {
    failure = std::current_exception();
  }
  for (Pending& p : round) p.ack(failure);
  return synced;
}

}  // namespace sigmad::server
