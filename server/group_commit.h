// Group commit for FsyncPolicy::kBatch: sessions write their records to the
// WAL at once and hand the acknowledgement here with the record's lsn; one
// thread takes everything queued, makes the WAL durable through the
// highest lsn of the round with ONE fdatasync (every session's records are
// in the same file), then runs the round's acknowledgements in queue order.
// While one round syncs, the next one gathers, so the delay of an
// acknowledgement is at most about two fdatasyncs.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "durable_log.h"

namespace sigmad::server {

struct GroupCommitStats {
  std::uint64_t rounds = 0;
  std::uint64_t syncs = 0;  // fdatasync calls of the rounds
  std::uint64_t acks = 0;
};

class GroupCommitter {
 public:
  // `sync(lsn)` makes the log durable through `lsn`, returns whether it
  // called fdatasync, and throws on failure.
  explicit GroupCommitter(std::function<bool(std::uint64_t)> sync);
  // Commits what is queued, then joins the thread.
  ~GroupCommitter();
  GroupCommitter(const GroupCommitter&) = delete;
  GroupCommitter& operator=(const GroupCommitter&) = delete;

  // The record `lsn` must be written already. After Stop(), syncs at once
  // on the caller's thread.
  void Enqueue(std::uint64_t lsn, AckCallback ack);
  void Stop();
  GroupCommitStats stats() const;

 private:
  struct Pending {
    std::uint64_t lsn;
    AckCallback ack;
  };
  void Loop();
  // Syncs through the round's last lsn and acknowledges it; returns
  // whether it synced.
  bool Commit(std::vector<Pending>& round);

  const std::function<bool(std::uint64_t)> sync_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::vector<Pending> queue_;
  GroupCommitStats stats_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace sigmad::server
