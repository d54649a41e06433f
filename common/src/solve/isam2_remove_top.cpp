// iSAM2 Alg. 2 (updating the Bayes tree): remove the top of the tree above
// the affected cliques, collect the orphans and the factors to re-eliminate.
#include <algorithm>

#include "sigmad/solve/isam2.h"

namespace sigmad {

void Isam2::RemoveTop(UpdateState& state) {
  state.removed.clear();
  state.orphans.clear();
  // Each marked clique and all its ancestors up to the root.
  for (std::uint32_t slot : state.marked) {
    for (std::int32_t c = static_cast<std::int32_t>(slot);
         c != Clique::kNone && removed_stamp_[c] != stamp_;
         c = tree_.clique(c).parent) {
      removed_stamp_[c] = stamp_;
      state.removed.push_back(static_cast<std::uint32_t>(c));
    }
  }
  // When most of the tree goes anyway, re-eliminate all of it with a fresh
  // global ordering.
  const std::size_t n = theta_.size();
  state.batch =
      state.old_num_slots > 0 &&
      static_cast<double>(state.removed.size() + n - state.old_num_slots) >=
          options_.batch_fraction * static_cast<double>(n);
  if (state.batch) {
    state.removed.clear();
    for (std::uint32_t s = 0; s < state.old_num_slots; ++s) {
      removed_stamp_[s] = stamp_;
      state.removed.push_back(s);
    }
  }
  for (std::uint32_t c : state.removed) {
    tree_.ForEachChild(c, [&](std::uint32_t child) {
      if (removed_stamp_[child] != stamp_) state.orphans.push_back(child);
    });
  }
  for (std::uint32_t c : state.removed) tree_.clique(c).Unlink();
  std::erase_if(tree_.mutable_roots(),
                [&](std::uint32_t r) { return removed_stamp_[r] == stamp_; });
  for (std::uint32_t s = static_cast<std::uint32_t>(state.old_num_slots); s < n;
       ++s) {
    removed_stamp_[s] = stamp_;
    state.removed.push_back(s);
  }
}

void Isam2::GatherFactors(UpdateState& state) {
  // The factors whose keys all lie in the removed top; a factor with a key
  // outside lives on in an orphan's subtree and reaches the top through the
  // orphan's cached marginal.
  state.gathered.clear();
  for (std::uint32_t v : state.removed) {
    slot_factors_.ForEach(v, [&](std::uint32_t f) {
      if (factor_stamp_[f] == stamp_) return;
      const auto& slots = factor_slots_[f];
      if (removed_stamp_[slots[0]] != stamp_ ||
          removed_stamp_[slots[1]] != stamp_) {
        return;
      }
      factor_stamp_[f] = stamp_;
      state.gathered.push_back(f);
    });
  }
}

void Isam2::AttachOrphans(UpdateState& state) {
  // An orphan's marginal was absorbed by the clique of its separator key
  // eliminated first: that clique is its new parent.
  for (std::uint32_t o : state.orphans) {
    Clique& orphan = tree_.clique(o);
    const std::span<const std::uint32_t> sep = orphan.separator();
    std::uint32_t parent = sep.front();
    for (std::uint32_t s : sep) {
      if (elim_pos_[s] < elim_pos_[parent]) parent = s;
    }
    orphan.parent = static_cast<std::int32_t>(parent);
    tree_.AddChild(parent, o);
  }
}

}  // namespace sigmad
