// How the arrays of a growing session grow. A stream's length is not known
// in advance, so a session's per-pose and per-factor arrays grow as poses
// arrive; std::vector doubles, which leaves up to half of every array
// unused right after a step and, since a smoother's arrays all step at the
// same lengths, took a d1 session from 879 to 1,478 bytes per pose between
// 1,024 and 1,025 poses (issue 16; session_memory_bench). Growing by a
// quarter bounds the unused part by a fifth of what is held, for ~4 copies
// of each element over its life instead of ~2.
#pragma once

#include <algorithm>
#include <cstddef>

namespace sigmad {

// The capacity to take when `needed` elements must fit in `capacity`: the
// same when they fit, else a quarter more (16 at least), or `needed`.
inline std::size_t GrownCapacity(std::size_t needed, std::size_t capacity) {
  if (needed <= capacity) return capacity;
  return std::max(needed, capacity + std::max<std::size_t>(capacity / 4, 16));
}

// Makes room in `v` (a std::vector) for `extra` more elements, growing by
// GrownCapacity; then push_back, insert and resize up to it do not
// reallocate.
template <typename Vector>
void ReserveFor(Vector& v, std::size_t extra) {
  const std::size_t needed = v.size() + extra;
  if (needed > v.capacity()) v.reserve(GrownCapacity(needed, v.capacity()));
}

// Resizes `v` to `n`, reserving exactly `n` first: std::vector's own resize
// may double the capacity.
template <typename Vector, typename... Value>
void ResizeExactly(Vector& v, std::size_t n, const Value&... value) {
  if (n > v.capacity()) v.reserve(n);
  v.resize(n, value...);
}

}  // namespace sigmad
