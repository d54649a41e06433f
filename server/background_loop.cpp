#include "background_loop.h"

#include <utility>

namespace sigmad::server {

BackgroundLoop::BackgroundLoop(std::function<void()> work,
                               std::optional<std::chrono::milliseconds> period)
    : work_(std::move(work)), period_(period), thread_([this] { Loop(); }) {}

BackgroundLoop::~BackgroundLoop() { Stop(); }

void BackgroundLoop::Wake() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    woken_ = true;
  }
  wake_.notify_one();
}

void BackgroundLoop::Stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
}

void BackgroundLoop::Loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    const auto ready = [this] { return stop_ || woken_; };
    if (period_) {
      wake_.wait_for(lock, *period_, ready);
    } else {
      wake_.wait(lock, ready);
    }
    if (stop_) return;
    woken_ = false;
    lock.unlock();
    work_();
    lock.lock();
  }
}

}  // namespace sigmad::server
