#include "wal.h"

#include <cstdio>
#include <system_error>
#include <utility>

#include "sigmad/error.h"
#include "wal_record.h"

namespace sigmad::server {
namespace {

constexpr const char* kSegmentSuffix = ".wal";
constexpr std::size_t kLsnDigits = 20;

std::uint64_t FileBytes(const std::filesystem::path& path) {
  std::error_code ec;
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  return ec ? 0 : static_cast<std::uint64_t>(bytes);
}

}  // namespace

std::string Wal::SegmentName(std::uint64_t first_lsn) {
  char name[kLsnDigits + 8];
  std::snprintf(name, sizeof name, "%020llu%s",
                static_cast<unsigned long long>(first_lsn), kSegmentSuffix);
  return name;
}

std::optional<std::uint64_t> Wal::SegmentLsn(
    const std::filesystem::path& file) {
  const std::string name = file.filename().string();
  if (name.size() != kLsnDigits + 4 || !name.ends_with(kSegmentSuffix)) {
    return std::nullopt;
  }
  std::uint64_t lsn = 0;
  for (std::size_t i = 0; i < kLsnDigits; ++i) {
    const char c = name[i];
    if (c < '0' || c > '9') return std::nullopt;
    const std::uint64_t digit = static_cast<std::uint64_t>(c - '0');
    if (lsn > (UINT64_MAX - digit) / 10) return std::nullopt;
    lsn = lsn * 10 + digit;
  }
  return lsn;
}

Wal::Wal(std::filesystem::path dir, std::uint64_t segment_bytes, bool sync,
         std::uint64_t next_lsn, std::vector<std::filesystem::path> closed,
         std::function<void()> on_roll, bool write_at_sync)
    : dir_(std::move(dir)),
      segment_bytes_(segment_bytes),
      sync_(sync),
      on_roll_(std::move(on_roll)),
      write_at_sync_(write_at_sync),
      closed_(std::move(closed)),
      next_lsn_(next_lsn),
      synced_lsn_(next_lsn - 1) {
  for (const std::filesystem::path& segment : closed_) {
    closed_bytes_ += FileBytes(segment);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  Open(next_lsn);
}

void Wal::Open(std::uint64_t first_lsn) {
  current_ = LogWriter::Create(dir_ / SegmentName(first_lsn), {}, sync_,
                               kWalSegmentVersion);
  current_records_ = 0;
  if (sync_) {
    SyncDirectory(dir_);
    syncs_ += 2;  // the new segment's header and the directory
  }
}

void Wal::WritePending() {
  if (pending_.empty()) return;
  try {
    current_->AppendFrames(pending_);
  } catch (...) {
    broken_.store(true);
    throw;
  }
  pending_.clear();
}

void Wal::Roll() {
  WritePending();
  if (sync_) {
    current_->Sync();
    ++syncs_;
    synced_lsn_ = next_lsn_ - 1;
  }
  closed_bytes_ += current_->bytes();
  closed_.push_back(current_->path());
  Open(next_lsn_);
}

std::uint64_t Wal::Append(std::uint64_t session, std::string_view json) {
  if (broken_.load()) {
    throw IoError("the write-ahead log in " + dir_.string() +
                  " failed an earlier write or sync; restart the daemon to "
                  "reload what it holds");
  }
  bool rolled = false;
  std::uint64_t lsn = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      const std::string payload = EncodeWalPayload(next_lsn_, session, json);
      if (current_records_ > 0 && current_->bytes() + pending_.size() +
                                          kRecordHeaderBytes + payload.size() >
                                      segment_bytes_) {
        Roll();
        rolled = true;
      }
      if (write_at_sync_) {
        pending_ += FrameRecord(payload);
      } else {
        current_->Append(payload);
      }
    } catch (...) {
      broken_.store(true);
      throw;
    }
    ++current_records_;
    lsn = next_lsn_++;
  }
  if (rolled && on_roll_) on_roll_();
  return lsn;
}

bool Wal::SyncThrough(std::uint64_t lsn) {
  std::shared_ptr<LogWriter> segment;
  std::uint64_t target = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (synced_lsn_ >= lsn) return false;
    WritePending();
    segment = current_;
    target = next_lsn_ - 1;
  }
  // Older segments were synced when they were rolled.
  try {
    segment->Sync();
  } catch (...) {
    broken_.store(true);
    throw;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  ++syncs_;
  synced_lsn_ = std::max(synced_lsn_, target);
  return true;
}

std::uint64_t Wal::written() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return next_lsn_ - 1;
}

std::vector<std::filesystem::path> Wal::Closed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return closed_;
}

std::vector<std::filesystem::path> Wal::Segments() {
  std::lock_guard<std::mutex> lock(mutex_);
  WritePending();
  std::vector<std::filesystem::path> out = closed_;
  out.push_back(current_->path());
  return out;
}

void Wal::Remove(const std::filesystem::path& segment) {
  const std::uint64_t bytes = FileBytes(segment);
  std::error_code ec;
  std::filesystem::remove(segment, ec);
  if (ec) {
    throw IoError("cannot remove " + segment.string() + ": " + ec.message());
  }
  std::lock_guard<std::mutex> lock(mutex_);
  std::erase(closed_, segment);
  closed_bytes_ -= std::min(closed_bytes_, bytes);
}

WalStats Wal::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  WalStats out;
  out.segments = closed_.size() + 1;
  out.bytes = closed_bytes_ + current_->bytes() + pending_.size();
  out.syncs = syncs_;
  out.written_lsn = next_lsn_ - 1;
  out.synced_lsn = synced_lsn_;
  return out;
}

}  // namespace sigmad::server
