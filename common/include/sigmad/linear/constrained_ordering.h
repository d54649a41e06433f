// Fill-reducing elimination ordering with constraint groups, by CCOLAMD:
// variables of group 0 are eliminated first, then group 1, ... (iSAM2 puts
// the variables of new factors last, so that they stay at the root).
#pragma once

#include <cstdint>
#include <vector>

namespace sigmad {

class ConstrainedOrdering {
 public:
  // `n` variables; factor k connects row_vars[row_ptr[k] .. row_ptr[k+1]),
  // local indices in [0, n). group[i] is variable i's constraint group.
  // Writes a permutation of 0..n-1 to `order` (order[p] = variable
  // eliminated p-th). Deterministic. Throws Error(kInternal) if CCOLAMD
  // fails.
  void Compute(int n, const std::vector<std::int32_t>& row_ptr,
               const std::vector<std::int32_t>& row_vars,
               const std::vector<std::int32_t>& group,
               std::vector<std::int32_t>* order);

  // Heap bytes of its scratch (capacities).
  std::size_t MemoryBytes() const {
    return (a_.capacity() + p_.capacity() + cmember_.capacity() +
            count_.capacity()) *
           sizeof(int);
  }

 private:
  // cmember_'s groups renumbered 0, 1, ... in order when one is outside
  // [0, n), which CCOLAMD does not take.
  void CompactGroups(int n);

  std::vector<int> a_, p_, cmember_, count_;
};

}  // namespace sigmad
