#include "wal_session_log.h"

#include <string>
#include <utility>

#include "sigmad/error.h"
#include "store.h"

namespace sigmad::server {

WalSessionLog::WalSessionLog(Store& store, std::uint64_t session,
                             std::shared_ptr<SessionFile> file,
                             std::size_t records)
    : store_(store),
      session_(session),
      file_(std::move(file)),
      records_(records) {}

bool WalSessionLog::broken() const {
  return stale_->load() || store_.wal_broken();
}

void WalSessionLog::Append(std::string_view record, AckCallback ack) {
  if (stale_->load()) {
    throw IoError("session s-" + std::to_string(session_) +
                  " holds a change that was not stored; it is reloaded from "
                  "the store on its next request");
  }
  try {
    store_.AppendSession(
        session_, record,
        [stale = stale_, ack = std::move(ack)](std::exception_ptr e) {
          if (e) stale->store(true);
          ack(e);
        });
  } catch (...) {
    stale_->store(true);
    throw;
  }
  ++records_;
}

void WalSessionLog::Rewrite(std::string_view record) {
  if (broken()) {
    throw IoError("session s-" + std::to_string(session_) +
                  ": the store refuses writes now");
  }
  try {
    // The snapshot must not hold a change whose record a failure could
    // still drop: the records before it become durable first.
    store_.SyncWritten();
    file_->Replace(record, store_.wal_position());
  } catch (...) {
    stale_->store(true);
    throw;
  }
  records_ = 1;
}

}  // namespace sigmad::server
