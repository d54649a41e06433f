// Group commit for FsyncPolicy::kBatch: writers append their records to the
// OS at once and hand the acknowledgement here; one thread takes everything
// queued, fdatasyncs each log of the round once, then runs the
// acknowledgements in queue order. While one round syncs, the next one
// gathers, so the delay of an acknowledgement is at most about two fsyncs
// and the cost of one fsync is shared by all requests of a round, across
// sessions.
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
  GroupCommitter();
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
  static void Commit(std::vector<Pending>& round, GroupCommitStats* stats);

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::vector<Pending> queue_;
  GroupCommitStats stats_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace sigmad::server
