#include "file_log.h"

#include <span>
#include <string>
#include <utility>

#include "sigmad/error.h"

namespace sigmad::server {

FileLog::FileLog(std::shared_ptr<LogWriter> writer, std::size_t records,
                 bool sync)
    : writer_(std::move(writer)), records_(records), sync_(sync) {}

void FileLog::Append(std::string_view record, AckCallback ack) {
  if (broken_.load()) {
    throw IoError("the log " + writer_->path().string() +
                  " failed an earlier write; restart the daemon to reload "
                  "what it holds");
  }
  try {
    writer_->Append(record);
    ++records_;
    if (sync_) writer_->Sync();
  } catch (...) {
    broken_.store(true);
    throw;
  }
  ack(nullptr);
}

void FileLog::Rewrite(std::string_view record) {
  const std::string payload(record);
  try {
    writer_ = ReplaceLogFile(writer_->path(), std::span(&payload, 1), sync_);
  } catch (...) {
    broken_.store(true);
    throw;
  }
  records_ = 1;
}

}  // namespace sigmad::server
