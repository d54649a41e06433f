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

void Values::Insert(Key key, const SE2& pose) {
  const auto [it, inserted] = slot_.try_emplace(key, keys_.size());
  if (!inserted) {
    throw InvalidArgumentError("pose " + std::to_string(key) +
                               " already has a value");
  }
  keys_.push_back(key);
  poses_.push_back(pose);
}

void Values::InsertOrAssign(Key key, const SE2& pose) {
  const auto it = slot_.find(key);
  if (it == slot_.end()) {
    Insert(key, pose);
  } else {
    poses_[it->second] = pose;
  }
}

const SE2& Values::At(Key key) const { return poses_[Slot(key)]; }

SE2& Values::At(Key key) { return poses_[Slot(key)]; }

std::size_t Values::Slot(Key key) const {
  const auto it = slot_.find(key);
  if (it == slot_.end()) ThrowMissing(key);
  return it->second;
}

void Values::Truncate(std::size_t n) {
  for (std::size_t i = n; i < keys_.size(); ++i) slot_.erase(keys_[i]);
  if (n < keys_.size()) {
    keys_.resize(n);
    poses_.resize(n);
  }
}

void Values::Reserve(std::size_t n) {
  keys_.reserve(n);
  poses_.reserve(n);
  slot_.reserve(n);
}

std::size_t Values::MemoryBytes() const {
  return HeapBytes(keys_) + HeapBytes(poses_) + HeapBytes(slot_);
}

}  // namespace sigmad
