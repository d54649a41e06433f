// What a session or a job appends its records to: a session's records go to
// the daemon's one WAL (wal_session_log.h), a job's to its own file
// (file_log.h). Appended to by one thread at a time (a session's strand, a
// job's thread).
#pragma once

#include <cstddef>
#include <exception>
#include <functional>
#include <string_view>

namespace sigmad::server {

// Called once; with null when the record is durable, else the failure.
using AckCallback = std::function<void(std::exception_ptr)>;

class DurableLog {
 public:
  virtual ~DurableLog() = default;

  // Writes `record`; `ack` runs once it is durable under the fsync policy
  // (at once, or on the commit thread for batch), with the failure if the
  // sync failed. Throws IoError when the record could not be written (then
  // `ack` is never called, and the log refuses further appends: what is in
  // memory is ahead of the disk).
  virtual void Append(std::string_view record, AckCallback ack) = 0;
  // What the log holds becomes this one record, atomically (temp file,
  // fsync, rename, fsync dir). Throws IoError; the log then refuses
  // appends (on disk is either the old state or the new one, both whole).
  virtual void Rewrite(std::string_view record) = 0;
  // Records held (since the last Rewrite, which counts as one).
  virtual std::size_t records() const = 0;
  // Whether the log takes no appends now (a failure, or the store
  // refusing writes).
  virtual bool broken() const = 0;
  // Whether its owner holds in memory a change the log refused (an append
  // that threw or was acknowledged with a failure): what is in memory is
  // then ahead of what is stored, and is to be reloaded from the store.
  virtual bool stale() const { return false; }
};

}  // namespace sigmad::server
