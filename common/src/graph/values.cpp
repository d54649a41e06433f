#include "sigmad/graph/values.h"

#include <string>

#include "sigmad/error.h"
#include "sigmad/util/memory_bytes.h"

namespace sigmad {
namespace {

[[noreturn]] void ThrowMissing(Key key) {
  throw NotFoundError("no value for pose " + std::to_string(key));
}

}  // namespace

std::size_t Values::Find(Key key) const {
  if (consecutive()) {
    if (keys_.empty() || key < keys_.front()) return kAbsent;
    const Key offset = key - keys_.front();
    return offset < keys_.size() ? static_cast<std::size_t>(offset) : kAbsent;
  }
  const auto it = slot_.find(key);
  return it == slot_.end() ? kAbsent : it->second;
}

void Values::Insert(Key key, const SE2& pose) {
  if (Find(key) != kAbsent) {
    throw InvalidArgumentError("pose " + std::to_string(key) +
                               " already has a value");
  }
  const bool next_in_sequence =
      keys_.empty() ||
      (key >= keys_.front() && key - keys_.front() == keys_.size());
  if (consecutive() && !next_in_sequence) {
    // The sequence ends here: from now on the map names every slot.
    slot_.reserve(keys_.capacity());
    for (std::size_t i = 0; i < keys_.size(); ++i) slot_.emplace(keys_[i], i);
  }
  if (!consecutive()) slot_.emplace(key, keys_.size());
  keys_.push_back(key);
  poses_.push_back(pose);
}

void Values::InsertOrAssign(Key key, const SE2& pose) {
  const std::size_t slot = Find(key);
  if (slot == kAbsent) {
    Insert(key, pose);
  } else {
    poses_[slot] = pose;
  }
}

const SE2& Values::At(Key key) const { return poses_[Slot(key)]; }

SE2& Values::At(Key key) { return poses_[Slot(key)]; }

std::size_t Values::Slot(Key key) const {
  const std::size_t slot = Find(key);
  if (slot == kAbsent) ThrowMissing(key);
  return slot;
}

void Values::Truncate(std::size_t n) {
  if (n >= keys_.size()) return;
  if (!consecutive()) {
    for (std::size_t i = n; i < keys_.size(); ++i) slot_.erase(keys_[i]);
  }
  keys_.resize(n);
  poses_.resize(n);
  // The map stays for what is left (a map with every key is always right),
  // unless nothing is left.
  if (keys_.empty()) slot_.clear();
}

void Values::Reserve(std::size_t n) {
  keys_.reserve(n);
  poses_.reserve(n);
  if (!consecutive()) slot_.reserve(n);
}

std::size_t Values::MemoryBytes() const {
  return HeapBytes(keys_) + HeapBytes(poses_) + HeapBytes(slot_);
}

}  // namespace sigmad
