#include "process_memory.h"

#include <unistd.h>

#include <cctype>
#include <exception>
#include <fstream>
#include <string>

namespace sigmad::server {
namespace {

std::size_t PageBytes() {
  const long page = sysconf(_SC_PAGESIZE);
  return page > 0 ? static_cast<std::size_t>(page) : 0;
}

}  // namespace

std::size_t ResidentBytes() {
  // statm: size resident shared text lib data dt, in pages.
  std::ifstream statm("/proc/self/statm");
  std::size_t size = 0;
  std::size_t resident = 0;
  if (!(statm >> size >> resident)) return 0;
  return resident * PageBytes();
}

std::size_t ParseCgroupMemoryLimit(const std::string& text) {
  std::size_t end = 0;
  unsigned long long bytes = 0;
  try {
    bytes = std::stoull(text, &end);
  } catch (const std::exception&) {
    return 0;  // "max", or nothing readable
  }
  for (std::size_t i = end; i < text.size(); ++i) {
    if (!std::isspace(static_cast<unsigned char>(text[i]))) return 0;
  }
  return static_cast<std::size_t>(bytes);
}

std::size_t PhysicalMemoryBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES);
  std::size_t bytes =
      pages > 0 ? static_cast<std::size_t>(pages) * PageBytes() : 0;
  for (const char* path : {"/sys/fs/cgroup/memory.max",
                           "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
    std::ifstream file(path);
    std::string text;
    if (!std::getline(file, text)) continue;
    const std::size_t limit = ParseCgroupMemoryLimit(text);
    if (limit != 0 && (bytes == 0 || limit < bytes)) bytes = limit;
  }
  return bytes;
}

}  // namespace sigmad::server
