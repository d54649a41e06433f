// A log of its own file, for a job (<dir>/jobs/j-<n>.log, format version 1
// of record_log.h): jobs append a checkpoint per iteration, rare next to
// session updates, so each record is fdatasynced on the job's own thread
// (every policy but none) instead of going through the WAL.
#pragma once

#include <atomic>
#include <cstddef>
#include <memory>
#include <string_view>

#include "durable_log.h"
#include "record_log.h"

namespace sigmad::server {

class FileLog : public DurableLog {
 public:
  FileLog(std::shared_ptr<LogWriter> writer, std::size_t records, bool sync);

  void Append(std::string_view record, AckCallback ack) override;
  void Rewrite(std::string_view record) override;
  std::size_t records() const override { return records_; }
  bool broken() const override { return broken_.load(); }

 private:
  std::shared_ptr<LogWriter> writer_;
  std::size_t records_;
  const bool sync_;
  std::atomic<bool> broken_{false};
};

}  // namespace sigmad::server
