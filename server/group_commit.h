// Group commit for FsyncPolicy::kBatch: writers append their records to the
// OS at once and hand the acknowledgement here; one thread takes everything
// queued, fdatasyncs each log of the round once, then runs the
// acknowledgements in queue order. While one round syncs, the next one
// gathers, so the delay of an acknowledgement is at most about two fsyncs.
// The syncs of a round's logs run concurrently: the file system joins them
// into one journal commit (ext4 here: 8 logs synced one after the other
// took 36 ms, concurrently 3.7 ms, one alone 4.5 ms), so one commit is
// shared by the requests of a round across sessions. With 256 sessions and
// 256 requests in flight, 32 concurrent syncs served about 10,000 updates/s
// here where 8 served 6,000-8,000.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "record_log.h"
#include "sigmad/util/thread_pool.h"

namespace sigmad::server {

// Called once; with null when the record is durable, else the failure.
using AckCallback = std::function<void(std::exception_ptr)>;

struct GroupCommitStats {
  std::uint64_t rounds = 0;
  std::uint64_t syncs = 0;  // fdatasync calls
  std::uint64_t acks = 0;
};

class GroupCommitter {
 public:
  // Up to `sync_threads` fdatasyncs at once.
  explicit GroupCommitter(int sync_threads = 32);
  // Commits what is queued, then joins the thread.
  ~GroupCommitter();
  GroupCommitter(const GroupCommitter&) = delete;
  GroupCommitter& operator=(const GroupCommitter&) = delete;

  // `log` must already hold the record. After Stop(), syncs at once on the
  // caller's thread.
  void Enqueue(std::shared_ptr<LogWriter> log, AckCallback ack);
  void Stop();
  GroupCommitStats stats() const;

 private:
  struct Pending {
    std::shared_ptr<LogWriter> log;
    AckCallback ack;
  };
  void Loop();
  void Commit(std::vector<Pending>& round, GroupCommitStats* stats);

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::vector<Pending> queue_;
  GroupCommitStats stats_;
  bool stop_ = false;
  ThreadPool syncs_;  // used by the commit thread only
  std::thread thread_;
};

}  // namespace sigmad::server
