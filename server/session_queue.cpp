#include "session_queue.h"

#include <spdlog/spdlog.h>

#include <exception>
#include <utility>

namespace sigmad::server {

std::shared_ptr<SessionQueue> SessionQueue::Inline() {
  return std::make_shared<SessionQueue>([](Task task) { task(); });
}

void SessionQueue::Post(Task task) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    waiting_.push_back(std::move(task));
    if (busy_) return;
    busy_ = true;
  }
  SpawnDrain();
}

void SessionQueue::RunHereOrPost(Task task) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (busy_) {
      waiting_.push_back(std::move(task));
      return;
    }
    busy_ = true;
  }
  RunGuarded(task);
  ReleaseOrSpawn();
}

void SessionQueue::Drain() {
  std::vector<Task> batch;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    batch.swap(waiting_);
  }
  for (Task& task : batch) RunGuarded(task);
  ReleaseOrSpawn();
}

void SessionQueue::ReleaseOrSpawn() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (waiting_.empty()) {
      busy_ = false;
      return;
    }
  }
  SpawnDrain();
}

void SessionQueue::SpawnDrain() {
  // Shared by the copies of the task: run once, or abandoned by the last.
  struct PendingDrain {
    std::shared_ptr<SessionQueue> queue;
    bool ran = false;
    ~PendingDrain() {
      if (!ran) queue->Abandon();
    }
  };
  auto pending = std::make_shared<PendingDrain>();
  pending->queue = shared_from_this();
  spawn_([pending] {
    pending->ran = true;
    pending->queue->Drain();
  });
}

void SessionQueue::Abandon() {
  std::vector<Task> dropped;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    dropped.swap(waiting_);
    busy_ = false;
  }
  if (!dropped.empty()) {
    spdlog::debug("a stopped pool dropped {} task(s) of a session",
                  dropped.size());
  }
  // Destroyed here, outside the lock: their replies are answered -32603.
}

void SessionQueue::RunGuarded(Task& task) {
  // The service's tasks answer their own errors; one that escapes must not
  // leave the session held forever.
  try {
    task();
  } catch (const std::exception& e) {
    spdlog::error("a session task failed: {}", e.what());
  } catch (...) {
    spdlog::error("a session task failed");
  }
}

}  // namespace sigmad::server
