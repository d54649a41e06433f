// A fixed pool of worker threads for data-parallel loops. Passed in by the
// caller (never global). ParallelFor hands out indices dynamically but the
// caller writes results by index and reduces them in index order, so results
// do not depend on the number of threads.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace sigmad {

class ThreadPool {
 public:
  // `threads` workers; 0 or 1 runs everything on the calling thread.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  // Number of distinct `worker` values passed to tasks (≥ 1).
  int workers() const { return static_cast<int>(threads_.size()) + 1; }

  // Calls task(index, worker) for every index in [0, n), worker in
  // [0, workers()); the calling thread takes part. Returns when all are done;
  // rethrows the first exception a task threw (the others still ran).
  void ParallelFor(std::size_t n,
                   const std::function<void(std::size_t, int)>& task);

 private:
  void WorkerLoop(int worker);
  // Runs tasks until none is left; `lock` is held on entry and exit and
  // released while a task runs.
  void RunTasks(int worker, std::unique_lock<std::mutex>& lock);

  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const std::function<void(std::size_t, int)>* task_ = nullptr;
  std::size_t next_ = 0;
  std::size_t count_ = 0;
  int busy_ = 0;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

}  // namespace sigmad
