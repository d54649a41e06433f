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
  return broken_.load() || store_.wal_broken();
}

void WalSessionLog::Append(std::string_view record, AckCallback ack) {
  if (broken_.load()) {
    throw IoError("session s-" + std::to_string(session_) +
                  " failed an earlier write; restart the daemon to reload "
                  "what is stored");
  }
  try {
    store_.AppendSession(session_, record, std::move(ack));
  } catch (...) {
    broken_.store(true);
    throw;
  }
  ++records_;
}

void WalSessionLog::Rewrite(std::string_view record) {
  try {
    file_->Replace(record, store_.wal_position());
  } catch (...) {
    broken_.store(true);
    throw;
  }
  records_ = 1;
}

}  // namespace sigmad::server
