// Values: an assignment of SE(2) poses to keys. Insertion-ordered and dense,
// so that a pose's slot (its index) is stable and cheap to use as a column
// block index. While the keys are consecutive in insertion order (k₀, k₀+1,
// ...: a stream's poses) a key's slot is k − k₀ and no map is kept; the
// first key out of that sequence builds the key → slot map (issue 16: the
// map was ~45 bytes per pose).
#pragma once

#include <cstddef>
#include <unordered_map>
#include <vector>

#include "sigmad/graph/key.h"
#include "sigmad/lie/se2.h"

namespace sigmad {

class Values {
 public:
  // Throws InvalidArgumentError if the key is already present.
  void Insert(Key key, const SE2& pose);
  // Inserts or overwrites.
  void InsertOrAssign(Key key, const SE2& pose);
  bool Contains(Key key) const { return Find(key) != kAbsent; }
  // Throws NotFoundError naming the key if it is absent.
  const SE2& At(Key key) const;
  SE2& At(Key key);
  // Index of the key in insertion order; throws NotFoundError.
  std::size_t Slot(Key key) const;

  std::size_t size() const { return keys_.size(); }
  bool empty() const { return keys_.empty(); }
  const std::vector<Key>& keys() const { return keys_; }
  const std::vector<SE2>& poses() const { return poses_; }
  const SE2& pose_at_slot(std::size_t slot) const { return poses_[slot]; }
  SE2& pose_at_slot(std::size_t slot) { return poses_[slot]; }
  void Reserve(std::size_t n);
  // Heap bytes held (capacities).
  std::size_t MemoryBytes() const;
  // Keeps the first n poses (in insertion order); keeps capacity.
  void Truncate(std::size_t n);
  void Clear() { Truncate(0); }

 private:
  static constexpr std::size_t kAbsent = static_cast<std::size_t>(-1);
  // The slot of `key`, or kAbsent.
  std::size_t Find(Key key) const;
  bool consecutive() const { return slot_.empty(); }

  std::vector<Key> keys_;
  std::vector<SE2> poses_;
  // Empty while the keys are consecutive.
  std::unordered_map<Key, std::size_t> slot_;
};

}  // namespace sigmad
