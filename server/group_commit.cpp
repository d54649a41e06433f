#include "group_commit.h"

#include <map>
#include <utility>

namespace sigmad::server {

GroupCommitter::GroupCommitter() : thread_([this] { Loop(); }) {}

GroupCommitter::~GroupCommitter() { Stop(); }

void GroupCommitter::Stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void GroupCommitter::Enqueue(std::shared_ptr<LogWriter> log, AckCallback ack) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!stop_) {
      queue_.push_back({std::move(log), std::move(ack)});
      wake_.notify_one();
      return;
    }
  }
  std::vector<Pending> round;
  round.push_back({std::move(log), std::move(ack)});
  Commit(round, nullptr);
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
    GroupCommitStats counted;
    Commit(round, &counted);
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.rounds += counted.rounds;
    stats_.syncs += counted.syncs;
    stats_.acks += counted.acks;
  }
}

void GroupCommitter::Commit(std::vector<Pending>& round,
                            GroupCommitStats* stats) {
  // One fdatasync per log of the round.
  std::map<LogWriter*, std::exception_ptr> outcome;
  for (const Pending& p : round) {
    auto [it, fresh] = outcome.try_emplace(p.log.get());
    if (!fresh) continue;
    try {
      p.log->Sync();
    } catch (...) {
      it->second = std::current_exception();
    }
  }
  for (Pending& p : round) p.ack(outcome[p.log.get()]);
  if (stats != nullptr) {
    stats->rounds = 1;
    stats->syncs = outcome.size();
    stats->acks = round.size();
  }
}

}  // namespace sigmad::server
