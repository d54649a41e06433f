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

// Once a leak the fuzzer found: a pool stopped while a session's task ran
// never ran the drain spawned for the tasks queued behind it, and those
// tasks, which hold their session (as the service's do) and so its queue,
// kept each other alive for good, with the replies they owed. The dropped
// drain now drops them.
TEST(SessionQueueStop, AStoppedPoolReleasesTheTasksItNeverRan) {
  struct Owner {  // a session: it holds its queue
    std::shared_ptr<SessionQueue> queue;
  };
  constexpr int kRounds = 20;
  for (int round = 0; round < kRounds; ++round) {
    auto pool = std::make_unique<asio::thread_pool>(1);
    auto owner = std::make_shared<Owner>();
    owner->queue =
        std::make_shared<SessionQueue>([&pool](std::function<void()> task) {
          asio::post(*pool, std::move(task));
        });
    std::promise<void> release;
    std::shared_future<void> released = release.get_future().share();
    std::promise<void> started;
    owner->queue->Post([&] {
      started.set_value();
      released.wait();
    });
    started.get_future().wait();
    auto reply = std::make_shared<int>(0);  // what a queued task owes
    std::weak_ptr<int> owed = reply;
    for (int i = 0; i < 3; ++i) {
      owner->queue->Post([owner, reply] { ++*reply; });
    }
    reply.reset();
    pool->stop();  // as Service::Stop does
    release.set_value();
    pool->join();
    pool.reset();
    std::weak_ptr<Owner> session = owner;
    owner.reset();
    EXPECT_TRUE(session.expired()) << "round " << round;
    EXPECT_TRUE(owed.expired()) << "round " << round;
  }
}

}  // namespace
}  // namespace sigmad::server
