#include "record_log.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "byte_order.h"
#include "crc32.h"
#include "sigmad/error.h"

namespace sigmad::server {
namespace {

constexpr char kMagic[8] = {'S', 'I', 'G', 'M', 'A', 'D', 'L', 'G'};
// How far past a bad record the reader looks for a good one before it calls
// the damage a torn tail.
constexpr std::size_t kResyncScanBytes = 64u << 20;

void PutU32(std::string& out, std::uint32_t v) { PutLittleEndian(out, v); }

std::uint32_t GetU32(std::string_view bytes, std::size_t at) {
  return GetLittleEndian<std::uint32_t>(bytes, at);
}

std::string Header(std::uint32_t version) {
  std::string out(kMagic, sizeof kMagic);
  PutU32(out, version);
  PutU32(out, 0);
  return out;
}

std::string ErrnoText(const std::string& what,
                      const std::filesystem::path& path) {
  return what + " " + path.string() + ": " + std::strerror(errno);
}

// Why the record at `at` is not good, or nullptr when it is.
const char* CheckRecord(std::string_view bytes, std::size_t at) {
  const std::size_t left = bytes.size() - at;
  if (left < kRecordHeaderBytes) return "incomplete record header";
  const std::uint32_t length = GetU32(bytes, at);
  if (length == 0 || length > kMaxRecordBytes) return "impossible length";
  if (length > left - kRecordHeaderBytes) return "record runs past the end";
  const std::string_view payload =
      bytes.substr(at + kRecordHeaderBytes, length);
  if (Crc32(payload) != GetU32(bytes, at + 4)) return "checksum mismatch";
  return nullptr;
}

void WriteAll(int fd, std::string_view data,
              const std::filesystem::path& path) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw IoError(ErrnoText("cannot write", path));
    }
    done += static_cast<std::size_t>(n);
  }
}

void DataSync(int fd, const std::filesystem::path& path) {
  while (::fdatasync(fd) != 0) {
    if (errno != EINTR) throw IoError(ErrnoText("cannot fdatasync", path));
  }
}

}  // namespace

std::string FrameRecord(std::string_view payload) {
  std::string out;
  out.reserve(kRecordHeaderBytes + payload.size());
  PutU32(out, static_cast<std::uint32_t>(payload.size()));
  PutU32(out, Crc32(payload));
  out.append(payload);
  return out;
}

std::optional<std::size_t> NextGoodRecord(std::string_view bytes,
                                          std::size_t at) {
  const std::size_t end = std::min(bytes.size(), at + kResyncScanBytes);
  for (std::size_t i = at + 1; i + kRecordHeaderBytes < end; ++i) {
    if (CheckRecord(bytes, i) == nullptr) return i;
  }
  return std::nullopt;
}

namespace {

// Throws ParseError unless `bytes` begin with the header of `expected` (or
// of AlsoReads(expected)); returns the header's version.
std::uint32_t CheckHeader(std::string_view bytes, const std::string& source,
                          std::uint32_t expected) {
  if (bytes.size() < kLogHeaderBytes ||
      std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) {
    throw ParseError(source, 0, "not a sigmad log (bad header)");
  }
  const std::uint32_t version = GetU32(bytes, 8);
  const std::uint32_t older = AlsoReads(expected);
  if (version != expected && (older == 0 || version != older)) {
    throw ParseError(
        source, 0,
        "log format version " + std::to_string(version) +
            ", expected version " + std::to_string(expected) +
            (older != 0 ? " or " + std::to_string(older) : std::string()) +
            " here");
  }
  return version;
}

template <typename Record>
BasicLogContents<Record> ScanRecords(std::string_view bytes, std::size_t at) {
  BasicLogContents<Record> out;
  out.file_bytes = bytes.size();
  while (at < bytes.size()) {
    const char* problem = CheckRecord(bytes, at);
    if (problem == nullptr) {
      const std::uint32_t length = GetU32(bytes, at);
      out.records.emplace_back(bytes.substr(at + kRecordHeaderBytes, length));
      at += kRecordHeaderBytes + length;
      continue;
    }
    // A bad record: the torn end of the last writes (nothing good follows),
    // or damage (a good record follows).
    if (NextGoodRecord(bytes, at)) {
      out.corruption = "offset " + std::to_string(at) + ": " + problem;
      out.corruption_offset = at;
    } else {
      out.torn_tail = true;
    }
    break;
  }
  out.valid_bytes = at;
  return out;
}

}  // namespace

LogContents ParseLog(std::string_view bytes, const std::string& source,
                     std::uint32_t expected) {
  const std::uint32_t version = CheckHeader(bytes, source, expected);
  LogContents out = ParseRecords(bytes, kLogHeaderBytes);
  out.version = version;
  return out;
}

LogView ViewLog(std::string_view bytes, const std::string& source,
                std::uint32_t expected) {
  const std::uint32_t version = CheckHeader(bytes, source, expected);
  LogView out = ScanRecords<std::string_view>(bytes, kLogHeaderBytes);
  out.version = version;
  return out;
}

LogContents ParseRecords(std::string_view bytes, std::size_t at) {
  return ScanRecords<std::string>(bytes, at);
}

std::string ReadFileBytes(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw IoError(ErrnoText("cannot open", path));
  std::string out;
  struct stat info {};
  std::size_t size = 1 << 16;
  if (::fstat(fd, &info) == 0 && info.st_size > 0) {
    size = static_cast<std::size_t>(info.st_size) + 1;  // +1: sees the end
  }
  out.resize(size);
  std::size_t done = 0;
  for (;;) {
    if (done == out.size()) out.resize(out.size() * 2);
    const ssize_t n = ::read(fd, out.data() + done, out.size() - done);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      const int saved = errno;
      ::close(fd);
      errno = saved;
      throw IoError(ErrnoText("cannot read", path));
    }
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
  out.resize(done);
  return out;
}

LogContents ReadLogFile(const std::filesystem::path& path,
                        std::uint32_t version) {
  return ParseLog(ReadFileBytes(path), path.string(), version);
}

std::shared_ptr<LogWriter> LogWriter::Create(
    const std::filesystem::path& path, std::span<const std::string> records,
    bool sync, std::uint32_t version) {
  const int fd =
      ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) throw IoError(ErrnoText("cannot create", path));
  std::shared_ptr<LogWriter> writer(new LogWriter(path, fd, 0));
  std::string data = Header(version);
  for (const std::string& record : records) data += FrameRecord(record);
  WriteAll(fd, data, path);
  writer->bytes_ = data.size();
  if (sync) writer->Sync();
  return writer;
}

std::shared_ptr<LogWriter> LogWriter::Open(const std::filesystem::path& path,
                                           std::uint64_t valid_bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) throw IoError(ErrnoText("cannot open", path));
  std::shared_ptr<LogWriter> writer(new LogWriter(path, fd, valid_bytes));
  if (::ftruncate(fd, static_cast<off_t>(valid_bytes)) != 0 ||
      ::lseek(fd, static_cast<off_t>(valid_bytes), SEEK_SET) < 0) {
    throw IoError(ErrnoText("cannot cut the torn tail of", path));
  }
  return writer;
}

LogWriter::~LogWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void LogWriter::Append(std::string_view payload) {
  if (payload.empty() || payload.size() > kMaxRecordBytes) {
    throw IoError("record of " + std::to_string(payload.size()) +
                  " bytes cannot be stored in " + path_.string());
  }
  AppendFrames(FrameRecord(payload));
}

void LogWriter::AppendFrames(std::string_view frames) {
  try {
    WriteAll(fd_, frames, path_);
  } catch (...) {
    // Leave no partial record behind for the next append to follow.
    if (::ftruncate(fd_, static_cast<off_t>(bytes_)) == 0) {
      ::lseek(fd_, static_cast<off_t>(bytes_), SEEK_SET);
    }
    throw;
  }
  bytes_ += frames.size();
}

void LogWriter::Sync() { DataSync(fd_, path_); }

void LogWriter::Truncate(std::uint64_t bytes) {
  if (::ftruncate(fd_, static_cast<off_t>(bytes)) != 0 ||
      ::lseek(fd_, static_cast<off_t>(bytes), SEEK_SET) < 0) {
    throw IoError(ErrnoText("cannot cut back", path_));
  }
  bytes_ = bytes;
}

void LogWriter::SetVersion(std::uint32_t version) {
  std::string bytes;
  PutU32(bytes, version);
  for (;;) {
    const ssize_t n = ::pwrite(fd_, bytes.data(), bytes.size(), 8);
    if (n == static_cast<ssize_t>(bytes.size())) return;
    if (n < 0 && errno == EINTR) continue;
    throw IoError(ErrnoText("cannot rewrite the header of", path_));
  }
}

void SyncDirectory(const std::filesystem::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw IoError(ErrnoText("cannot open directory", dir));
  const int rc = ::fsync(fd);
  const int saved = errno;
  ::close(fd);
  if (rc != 0) {
    errno = saved;
    throw IoError(ErrnoText("cannot fsync directory", dir));
  }
}

std::shared_ptr<LogWriter> ReplaceLogFile(const std::filesystem::path& path,
                                          std::span<const std::string> records,
                                          bool sync, std::uint32_t version,
                                          bool sync_directory) {
  std::filesystem::path temp = path;
  temp += ".tmp";
  std::shared_ptr<LogWriter> writer =
      LogWriter::Create(temp, records, sync, version);
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    throw IoError(ErrnoText("cannot rename " + temp.string() + " to", path));
  }
  writer->path_ = path;
  if (sync && sync_directory) {
    SyncDirectory(path.has_parent_path() ? path.parent_path()
                                         : std::filesystem::path("."));
  }
  return writer;
}

}  // namespace sigmad::server
