// Helpers of the tests that fill a small filesystem (the disk-full tests).
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>

namespace sigmad::testing {

// A file of `bytes` zeros (fewer if the filesystem fills first).
inline void WriteFiller(const std::filesystem::path& path,
                        std::uint64_t bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  ASSERT_GE(fd, 0) << std::strerror(errno);
  const std::string block(4096, '\0');
  for (std::uint64_t done = 0; done < bytes; done += block.size()) {
    if (::write(fd, block.data(), block.size()) <= 0) break;
  }
  ::close(fd);
}

// The bytes an unprivileged writer may still put on dir's filesystem.
inline std::uint64_t FreeBytes(const std::filesystem::path& dir) {
  struct statvfs info {};
  if (::statvfs(dir.c_str(), &info) != 0) return 0;
  return static_cast<std::uint64_t>(info.f_bavail) * info.f_frsize;
}

}  // namespace sigmad::testing
