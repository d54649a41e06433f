// What the operating system says about this process's memory and the
// machine's (Linux: /proc/self/statm, sysconf).
#pragma once

#include <cstddef>

namespace sigmad::server {

// The process's resident set in bytes; 0 when it cannot be read.
std::size_t ResidentBytes();
// The machine's physical memory in bytes; 0 when unknown.
std::size_t PhysicalMemoryBytes();

}  // namespace sigmad::server
