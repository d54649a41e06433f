#include "sigmad/util/thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>

namespace sigmad {
namespace {

TEST(ThreadPool, RunsEveryIndexOnceOnValidWorkers) {
  for (int threads : {0, 1, 2, 4}) {
    ThreadPool pool(threads);
    std::vector<std::atomic<int>> hits(1000);
    std::atomic<bool> bad_worker{false};
    pool.ParallelFor(hits.size(), [&](std::size_t i, int worker) {
      hits[i].fetch_add(1);
      if (worker < 0 || worker >= pool.workers()) bad_worker = true;
    });
    for (auto& h : hits) EXPECT_EQ(h.load(), 1);
    EXPECT_FALSE(bad_worker.load());
  }
}

TEST(ThreadPool, IsReusableAndPropagatesExceptions) {
  ThreadPool pool(3);
  for (int round = 0; round < 50; ++round) {
    std::atomic<int> sum{0};
    pool.ParallelFor(17,
                     [&](std::size_t i, int) { sum += static_cast<int>(i); });
    EXPECT_EQ(sum.load(), 136);
  }
  std::atomic<int> ran{0};
  EXPECT_THROW(pool.ParallelFor(10,
                                [&](std::size_t i, int) {
                                  ++ran;
                                  if (i == 3) throw std::runtime_error("x");
                                }),
               std::runtime_error);
  EXPECT_EQ(ran.load(), 10);
  pool.ParallelFor(0, [](std::size_t, int) { FAIL(); });
}

}  // namespace
}  // namespace sigmad
