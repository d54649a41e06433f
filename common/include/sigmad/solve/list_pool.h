// Many short lists of small values in one pool: the smoother's slot →
// factors adjacency and the factors waiting for each front of an
// elimination. A vector per list cost a 24-byte header and a heap block
// (32 bytes from malloc however short) for every pose, ~56 bytes each
// (issue 16); here a list costs its first and last index and an element its
// value and a link. Lists keep insertion order, so the fronts are summed in
// the same order as before.
#pragma once

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "sigmad/util/growth.h"
#include "sigmad/util/memory_bytes.h"

namespace sigmad {

template <typename T>
class ListPool {
 public:
  static constexpr std::uint32_t kEnd = 0xffffffffu;

  std::size_t num_lists() const { return first_.size(); }
  // Grows to `n` lists; the new ones are empty.
  void Resize(std::size_t n) {
    if (n <= first_.size()) return;
    ResizeExactly(first_, n, kEnd);
    ResizeExactly(last_, n, kEnd);
  }
  // Empties every list (the count of lists and all capacity stay).
  void Clear() {
    std::fill(first_.begin(), first_.end(), kEnd);
    std::fill(last_.begin(), last_.end(), kEnd);
    nodes_.clear();
  }
  // `n` empty lists.
  void Assign(std::size_t n) {
    first_.assign(n, kEnd);
    last_.assign(n, kEnd);
    nodes_.clear();
  }

  void PushBack(std::uint32_t list, T value) {
    const auto node = static_cast<std::uint32_t>(nodes_.size());
    ReserveFor(nodes_, 1);
    nodes_.push_back({value, kEnd});
    if (last_[list] == kEnd) {
      first_[list] = node;
    } else {
      nodes_[last_[list]].next = node;
    }
    last_[list] = node;
  }
  // Takes back the pool's newest element, which must be the last of `list`
  // (an update undone, newest first). O(length of the list).
  void PopNewest(std::uint32_t list) {
    const auto node = static_cast<std::uint32_t>(nodes_.size() - 1);
    assert(last_[list] == node);
    if (first_[list] == node) {
      first_[list] = last_[list] = kEnd;
    } else {
      std::uint32_t before = first_[list];
      while (nodes_[before].next != node) before = nodes_[before].next;
      nodes_[before].next = kEnd;
      last_[list] = before;
    }
    nodes_.pop_back();
  }

  // Calls f(value) for the elements of `list` in insertion order. f may
  // push to other lists.
  template <typename F>
  void ForEach(std::uint32_t list, F&& f) const {
    for (std::uint32_t i = first_[list]; i != kEnd; i = nodes_[i].next) {
      const T value = nodes_[i].value;  // f may grow nodes_
      f(value);
    }
  }

  std::size_t MemoryBytes() const {
    return HeapBytes(first_) + HeapBytes(last_) + HeapBytes(nodes_);
  }

 private:
  struct Node {
    T value;
    std::uint32_t next;
  };
  std::vector<std::uint32_t> first_, last_;  // by list; kEnd when empty
  std::vector<Node> nodes_;
};

}  // namespace sigmad
