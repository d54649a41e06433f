#include "session_queue.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <stdexcept>
#include <thread>
#include <vector>

#include "asio.h"

namespace sigmad::server {
namespace {

using namespace std::chrono_literals;

class SessionQueueTest : public ::testing::Test {
 protected:
  std::shared_ptr<SessionQueue> NewQueue() {
    return std::make_shared<SessionQueue>([this](std::function<void()> task) {
      asio::post(pool_, std::move(task));
    });
  }
  // Every task posted so far has run.
  void Settle() { pool_.wait(); }

  asio::thread_pool pool_{2};
};

TEST_F(SessionQueueTest, AnIdleSessionRunsTheTaskOnTheCallingThread) {
  auto queue = NewQueue();
  std::thread::id ran_on;
  queue->RunHereOrPost([&] { ran_on = std::this_thread::get_id(); });
  // Run before the call returned, here.
  EXPECT_EQ(ran_on, std::this_thread::get_id());
}

TEST_F(SessionQueueTest, ABusySessionQueuesTheTaskBehindTheRunningOne) {
  auto queue = NewQueue();
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::promise<void> started;
  std::vector<int> order;  // touched by the session's tasks only
  queue->Post([&] {
    started.set_value();
    released.wait();
    order.push_back(1);
  });
  started.get_future().wait();
  std::thread::id ran_on;
  queue->RunHereOrPost([&] {
    ran_on = std::this_thread::get_id();
    order.push_back(2);
  });
  queue->Post([&] { order.push_back(3); });
  EXPECT_TRUE(order.empty());  // the caller was not held
  release.set_value();
  pool_.join();
  EXPECT_EQ(order, (std::vector<int>{1, 2, 3}));
  EXPECT_NE(ran_on, std::this_thread::get_id());
}

TEST_F(SessionQueueTest, TasksPostedWhileRunningHereGoToThePoolAfterIt) {
  auto queue = NewQueue();
  std::vector<int> order;
  std::thread::id second_on;
  queue->RunHereOrPost([&] {
    queue->Post([&] {
      second_on = std::this_thread::get_id();
      order.push_back(2);
    });
    order.push_back(1);
  });
  Settle();
  EXPECT_EQ(order, (std::vector<int>{1, 2}));
  EXPECT_NE(second_on, std::this_thread::get_id());
}

TEST_F(SessionQueueTest, ATaskThatThrowsDoesNotHoldTheSession) {
  auto queue = NewQueue();
  queue->RunHereOrPost([] { throw std::runtime_error("boom"); });
  bool ran = false;
  queue->RunHereOrPost([&] { ran = true; });
  EXPECT_TRUE(ran);
}

TEST_F(SessionQueueTest, ManyThreadsNeverRunTwoTasksOfOneSessionAtOnce) {
  auto queue = NewQueue();
  std::atomic<int> inside{0};
  std::atomic<bool> overlapped{false};
  long count = 0;  // not atomic: the queue is what serializes it
  auto task = [&] {
    if (inside.fetch_add(1) != 0) overlapped = true;
    ++count;
    inside.fetch_sub(1);
  };
  constexpr int kThreads = 4;
  constexpr int kTasks = 5000;
  std::vector<std::thread> callers;
  for (int t = 0; t < kThreads; ++t) {
    callers.emplace_back([&, t] {
      for (int i = 0; i < kTasks; ++i) {
        (i + t) % 2 == 0 ? queue->RunHereOrPost(task) : queue->Post(task);
      }
    });
  }
  for (std::thread& caller : callers) caller.join();
  Settle();
  EXPECT_FALSE(overlapped);
  EXPECT_EQ(count, static_cast<long>(kThreads) * kTasks);
}

}  // namespace
}  // namespace sigmad::server
