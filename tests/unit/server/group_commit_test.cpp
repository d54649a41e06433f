// The group committer: one sync per round through the round's last lsn,
// acknowledgements in order, failures to every one of the round.
#include "group_commit.h"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace sigmad::server {
namespace {

constexpr auto kDeadline = std::chrono::seconds(20);

// A sync that records what it was asked for; the first call waits until
// released, so that what is enqueued meanwhile forms the next round.
class FakeSync {
 public:
  bool Sync(std::uint64_t lsn) {
    std::unique_lock<std::mutex> lock(mutex_);
    calls_.push_back(lsn);
    cv_.notify_all();
    cv_.wait_for(lock, kDeadline, [&] { return released_; });
    if (fail_) throw std::runtime_error("disk gone");
    return true;
  }
  void Release() {
    std::lock_guard<std::mutex> lock(mutex_);
    released_ = true;
    cv_.notify_all();
  }
  bool AwaitCalls(std::size_t n) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, kDeadline, [&] { return calls_.size() >= n; });
  }
  std::vector<std::uint64_t> calls() {
    std::lock_guard<std::mutex> lock(mutex_);
    return calls_;
  }
  void set_fail() { fail_ = true; }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<std::uint64_t> calls_;
  bool released_ = false;
  bool fail_ = false;
};

struct Acked {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<int> order;
  int failed = 0;
  AckCallback Make(int i) {
    return [this, i](std::exception_ptr e) {
      std::lock_guard<std::mutex> lock(mutex);
      order.push_back(i);
      failed += e ? 1 : 0;
      cv.notify_all();
    };
  }
  bool Await(std::size_t n) {
    std::unique_lock<std::mutex> lock(mutex);
    return cv.wait_for(lock, kDeadline, [&] { return order.size() >= n; });
  }
};

TEST(GroupCommitterTest, OneSyncPerRoundThroughItsLastLsn) {
  FakeSync sync;
  Acked acked;
  GroupCommitter committer([&](std::uint64_t lsn) { return sync.Sync(lsn); });
  committer.Enqueue(1, acked.Make(0));
  ASSERT_TRUE(sync.AwaitCalls(1));
  // While the first round syncs, 20 records of any sessions gather.
  for (int i = 1; i <= 20; ++i) committer.Enqueue(1 + i, acked.Make(i));
  sync.Release();
  ASSERT_TRUE(acked.Await(21));
  committer.Stop();
  EXPECT_EQ(sync.calls(), (std::vector<std::uint64_t>{1, 21}));
  std::vector<int> expected;
  for (int i = 0; i <= 20; ++i) expected.push_back(i);
  EXPECT_EQ(acked.order, expected);
  EXPECT_EQ(acked.failed, 0);
  const GroupCommitStats stats = committer.stats();
  EXPECT_EQ(stats.rounds, 2u);
  EXPECT_EQ(stats.syncs, 2u);
  EXPECT_EQ(stats.acks, 21u);
}

TEST(GroupCommitterTest, AFailedSyncFailsEveryAckOfItsRound) {
  FakeSync sync;
  sync.set_fail();
  sync.Release();
  Acked acked;
  GroupCommitter committer([&](std::uint64_t lsn) { return sync.Sync(lsn); });
  for (int i = 0; i < 5; ++i) committer.Enqueue(i + 1, acked.Make(i));
  ASSERT_TRUE(acked.Await(5));
  EXPECT_EQ(acked.failed, 5);
}

TEST(GroupCommitterTest, StopCommitsWhatIsQueuedAndLaterSyncsInline) {
  FakeSync sync;
  sync.Release();
  Acked acked;
  GroupCommitter committer([&](std::uint64_t lsn) { return sync.Sync(lsn); });
  for (int i = 0; i < 50; ++i) committer.Enqueue(i + 1, acked.Make(i));
  committer.Stop();
  EXPECT_EQ(acked.order.size(), 50u);
  committer.Stop();  // twice is fine
  committer.Enqueue(51, acked.Make(50));
  EXPECT_EQ(acked.order.size(), 51u);  // on this thread, at once
  EXPECT_EQ(sync.calls().back(), 51u);
}

}  // namespace
}  // namespace sigmad::server
