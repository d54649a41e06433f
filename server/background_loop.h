// A thread that runs one piece of work whenever it is woken, or every
// `period` when one is given (the interval fsync, the segment folding).
#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>

namespace sigmad::server {

class BackgroundLoop {
 public:
  // `work` runs on the loop's thread, never twice at once; it must not
  // throw.
  BackgroundLoop(std::function<void()> work,
                 std::optional<std::chrono::milliseconds> period);
  // Stop().
  ~BackgroundLoop();
  BackgroundLoop(const BackgroundLoop&) = delete;
  BackgroundLoop& operator=(const BackgroundLoop&) = delete;

  // Runs the work soon (once more if it is running now).
  void Wake();
  // Waits for the work running now, if any, and joins the thread; the
  // work does not run again.
  void Stop();

 private:
  void Loop();

  const std::function<void()> work_;
  const std::optional<std::chrono::milliseconds> period_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool woken_ = false;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace sigmad::server
