// What the operating system says about this process's memory and the
// machine's (Linux: /proc/self/statm, sysconf).
#pragma once

#include <cstddef>
#include <string>

namespace sigmad::server {

// The process's resident set in bytes; 0 when it cannot be read.
std::size_t ResidentBytes();
// The memory this process may use in bytes: the machine's physical
// memory, or its control group's limit when that is lower (a container's
// --memory: cgroup v2 memory.max, v1 memory.limit_in_bytes); 0 when
// unknown.
std::size_t PhysicalMemoryBytes();
// A cgroup memory limit file's text ("max\n", "536870912\n"): the bytes,
// or 0 for no limit or text that is not a number.
std::size_t ParseCgroupMemoryLimit(const std::string& text);

}  // namespace sigmad::server
