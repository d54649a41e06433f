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
         std::function<void()> on_roll, bool write_at_sync,
         bool acked_when_written)
    : dir_(std::move(dir)),
      segment_bytes_(segment_bytes),
      sync_(sync),
      on_roll_(std::move(on_roll)),
      write_at_sync_(write_at_sync),
      acked_when_written_(acked_when_written || !sync),
      closed_(std::move(closed)),
      next_lsn_(next_lsn),
      synced_lsn_(next_lsn - 1) {
  for (const std::filesystem::path& segment : closed_) {
    closed_bytes_ += FileBytes(segment);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  Open(next_lsn);
}

std::shared_ptr<LogWriter> Wal::NewSegment(std::uint64_t first_lsn) {
  std::shared_ptr<LogWriter> segment = LogWriter::Create(
      dir_ / SegmentName(first_lsn), {}, sync_, kWalSegmentVersion);
  if (sync_) {
    SyncDirectory(dir_);
    syncs_ += 2;  // the new segment's header and the directory
  }
  return segment;
}

void Wal::Open(std::uint64_t first_lsn) {
  current_ = NewSegment(first_lsn);
  current_records_ = 0;
  synced_bytes_ = current_->bytes();
}

void Wal::Break(bool locked) {
  std::string error = "unknown failure";
  try {
    throw;
  } catch (const std::exception& e) {
    error = e.what();
  } catch (...) {
  }
  std::unique_lock<std::mutex> lock(mutex_, std::defer_lock);
  if (!locked) lock.lock();
  last_error_ = std::move(error);
  if (!broken_.exchange(true)) {
    ++failures_;
    DropUnacknowledged();
  }
}

void Wal::DropUnacknowledged() {
  const std::uint64_t kept_lsn =
      acked_when_written_ ? next_lsn_ - 1 - pending_records_ : synced_lsn_;
  if (kept_lsn + 1 < next_lsn_)
    dropped_.emplace_back(kept_lsn + 1, next_lsn_ - 1);
  pending_.clear();
  pending_records_ = 0;
  if (acked_when_written_) return;  // what is written is acknowledged
  try {
    current_->Truncate(synced_bytes_);
  } catch (const std::exception& e) {
    // The records after synced_bytes_ stay in the file: a restart would
    // bring back what no one was told was stored. Say so.
    last_error_ += std::string("; and ") + e.what();
  }
}

IoError Wal::Refusal() const {
  return IoError("the write-ahead log in " + dir_.string() +
                 " refuses writes since a write or sync failed (" +
                 last_error_ + "); the daemon retries every second");
}

void Wal::WritePending() {
  if (pending_.empty()) return;
  if (broken_.load()) throw Refusal();
  try {
    current_->AppendFrames(pending_);
  } catch (...) {
    Break(true);
    throw;
  }
  pending_.clear();
  pending_records_ = 0;
}

void Wal::Roll() {
  WritePending();
  if (sync_) {
    current_->Sync();
    ++syncs_;
    synced_lsn_ = next_lsn_ - 1;
    synced_bytes_ = current_->bytes();
  }
  std::shared_ptr<LogWriter> old = current_;
  Open(next_lsn_);
  closed_bytes_ += old->bytes();
  closed_.push_back(old->path());
}

std::uint64_t Wal::Append(std::uint64_t session, std::string_view json) {
  bool rolled = false;
  std::uint64_t lsn = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (broken_.load()) throw Refusal();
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
        ++pending_records_;
      } else {
        current_->Append(payload);
      }
    } catch (...) {
      if (!broken_.load()) Break(true);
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
  std::uint64_t bytes = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [first, last] : dropped_) {
      if (lsn >= first && lsn <= last) {
        throw IoError("record " + std::to_string(lsn) +
                      " of the write-ahead log was dropped when a write or "
                      "sync failed (" +
                      last_error_ + ")");
      }
    }
    if (synced_lsn_ >= lsn) return false;
    if (broken_.load()) throw Refusal();
    WritePending();
    segment = current_;
    target = next_lsn_ - 1;
    bytes = current_->bytes();
  }
  // Older segments were synced when they were rolled.
  try {
    segment->Sync();
  } catch (...) {
    Break(false);
    throw;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  ++syncs_;
  if (broken_.load() || segment != current_) return true;
  synced_lsn_ = std::max(synced_lsn_, target);
  synced_bytes_ = std::max(synced_bytes_, bytes);
  return true;
}

void Wal::Reopen() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!broken_.load()) return;
    std::shared_ptr<LogWriter> next = NewSegment(next_lsn_);
    std::shared_ptr<LogWriter> old = current_;
    if (old->path() == next->path()) {
      // The same name: an empty segment, made again.
    } else if (old->bytes() > kLogHeaderBytes) {
      if (sync_) old->Sync();  // the cut back
      closed_bytes_ += old->bytes();
      closed_.push_back(old->path());
    } else {
      std::error_code ec;
      std::filesystem::remove(old->path(), ec);
    }
    current_ = std::move(next);
    current_records_ = 0;
    synced_bytes_ = current_->bytes();
    synced_lsn_ = next_lsn_ - 1;
    // Counted before broken() turns false: whoever sees it take records
    // again also sees the recovery counted.
    ++recoveries_;
    broken_.store(false);
  }
  if (on_roll_) on_roll_();
}

bool Wal::Dropped(std::uint64_t lsn) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [first, last] : dropped_) {
    if (lsn >= first && lsn <= last) return true;
  }
  return false;
}

std::string Wal::last_error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_error_;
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
  out.failures = failures_;
  out.recoveries = recoveries_;
  out.broken = broken_.load();
  return out;
}

}  // namespace sigmad::server
