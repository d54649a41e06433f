// A session's DurableLog: its records go to the daemon's WAL (acknowledged
// under the fsync policy by the store), its snapshots and its tombstone to
// its own session file, covering the WAL up to the last record written.
// A record the store refused (its write or its sync failed) makes the log
// stale: the session then holds a change that is not stored, and is
// reloaded from the store (ServiceState::RequireSession) instead of being
// used again.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string_view>

#include "durable_log.h"
#include "session_file.h"

namespace sigmad::server {

class Store;

class WalSessionLog : public DurableLog {
 public:
  // `records`: what the session holds already (file and WAL).
  WalSessionLog(Store& store, std::uint64_t session,
                std::shared_ptr<SessionFile> file, std::size_t records);

  void Append(std::string_view record, AckCallback ack) override;
  // A snapshot or tombstone into the session file, covering the WAL up to
  // its last record (the session's own records all precede it: they are
  // written on the strand this runs on).
  void Rewrite(std::string_view record) override;
  std::size_t records() const override { return records_; }
  bool broken() const override;
  bool stale() const override { return stale_->load(); }

 private:
  Store& store_;
  const std::uint64_t session_;
  const std::shared_ptr<SessionFile> file_;
  std::size_t records_;
  // Shared with the acknowledgements in flight, which may outlive the log.
  std::shared_ptr<std::atomic<bool>> stale_ =
      std::make_shared<std::atomic<bool>>(false);
};

}  // namespace sigmad::server
