// iSAM2's linearization cache, kept for the newest factors only.
//
// An update re-eliminates the top of the Bayes tree, and in a stream the
// factors there are the newest ones: those are what a cache saves
// relinearizing, update after update, while the factors of poses long
// eliminated are read again only when a loop closure or a relinearization
// reaches them. So the cache is a ring over the last kCapacity factors, and
// an older factor is linearized afresh; a session holds a bounded cache
// instead of one entry per factor (~380 bytes per pose on a d1 chain).
//
// The capacity is measured (isam2_bench, d1 chains, per update against a
// cache of every factor): 64 entries cost 6-8 % (fluid relinearization
// reaches back further than 32 poses), 256 cost 1-3 % at 100-1000 poses and
// nothing measurable at 10,000; 256 entries are 70 kB per session at most.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "sigmad/lie/se2.h"

namespace sigmad {

// A linearized factor in information form: AᵢᵀAⱼ and r = −Aᵀb for its one
// or two poses (H01, H11 and r1 unused for a unary factor).
struct LinearizedBlocks {
  Matrix3 H00, H01, H11;
  Vector3 r0, r1;
};

class RecentLinearizations {
 public:
  static constexpr std::uint32_t kCapacity = 256;

  // Factor f's blocks if cached (and not invalidated since), else null.
  const LinearizedBlocks* Find(std::uint32_t f) const {
    const std::uint32_t i = f % kCapacity;
    if (i >= entries_.size() || entries_[i].owner != f + 1) return nullptr;
    return &entries_[i].blocks;
  }
  // The entry to fill with factor f's blocks (cached from then on),
  // evicting the factor kCapacity older. Invalidates earlier references.
  LinearizedBlocks& Store(std::uint32_t f) {
    const std::uint32_t i = f % kCapacity;
    if (i >= entries_.size()) entries_.resize(i + 1);
    entries_[i].owner = f + 1;
    return entries_[i].blocks;
  }
  // Factor f's linearization point moved.
  void Invalidate(std::uint32_t f) {
    const std::uint32_t i = f % kCapacity;
    if (i < entries_.size() && entries_[i].owner == f + 1) {
      entries_[i].owner = 0;
    }
  }
  // Factors n and later are gone (an update rolled back).
  void Truncate(std::uint32_t n) {
    for (Entry& e : entries_) {
      if (e.owner > n) e.owner = 0;
    }
  }
  void Clear() { entries_.clear(); }
  std::size_t MemoryBytes() const {
    return entries_.capacity() * sizeof(Entry);
  }

 private:
  struct Entry {
    std::uint32_t owner = 0;  // the factor's index + 1; 0: empty
    LinearizedBlocks blocks;
  };
  std::vector<Entry> entries_;
};

}  // namespace sigmad
