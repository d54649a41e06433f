#include "group_commit.h"

#include <algorithm>
#include <map>
#include <utility>

namespace sigmad::server {

GroupCommitter::GroupCommitter(int sync_threads)
    : syncs_(std::max(1, sync_threads) - 1), thread_([this] { Loop(); }) {}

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
  std::exception_ptr failure;
  try {
    log->Sync();
  } catch (...) {
    failure = std::current_exception();
  }
  ack(failure);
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
  // One fdatasync per log of the round, concurrently.
  std::map<LogWriter*, std::size_t> index;
  std::vector<LogWriter*> logs;
  for (const Pending& p : round) {
    if (index.try_emplace(p.log.get(), logs.size()).second) {
      logs.push_back(p.log.get());
    }
  }
  std::vector<std::exception_ptr> outcome(logs.size());
  syncs_.ParallelFor(logs.size(), [&](std::size_t i, int) {
    try {
      logs[i]->Sync();
    } catch (...) {
      outcome[i] = std::current_exception();
    }
  });
  for (Pending& p : round) p.ack(outcome[index[p.log.get()]]);
  if (stats != nullptr) {
    stats->rounds = 1;
    stats->syncs = logs.size();
    stats->acks = round.size();
  }
}

}  // namespace sigmad::server
