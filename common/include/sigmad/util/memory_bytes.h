// Heap bytes held by the containers a smoother is made of, counted from
// their capacities (what they hold, not what they use), so that a daemon
// can report and bound the memory of each session (issue 16).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <unordered_map>
#include <vector>

namespace sigmad {

template <typename T, typename A>
std::size_t HeapBytes(const std::vector<T, A>& v) {
  return v.capacity() * sizeof(T);
}

// Its bucket array plus one node (the pair and a next pointer) per element,
// as libstdc++ lays it out.
template <typename K, typename V, typename... Rest>
std::size_t HeapBytes(const std::unordered_map<K, V, Rest...>& m) {
  return m.bucket_count() * sizeof(void*) +
         m.size() * (sizeof(std::pair<const K, V>) + 2 * sizeof(void*));
}

template <typename Scalar, int R, int C, int O, int MR, int MC>
std::size_t HeapBytes(const Eigen::Matrix<Scalar, R, C, O, MR, MC>& m) {
  if constexpr (R != Eigen::Dynamic && C != Eigen::Dynamic) {
    return 0;
  } else {
    return static_cast<std::size_t>(m.size()) * sizeof(Scalar);
  }
}

}  // namespace sigmad
