#include "sigmad/linear/constrained_ordering.h"

#include <ccolamd.h>

#include <algorithm>

#include "sigmad/error.h"

namespace sigmad {

void ConstrainedOrdering::CompactGroups(int n) {
  // CCOLAMD reads a group number only in [0, n): beyond it (two new
  // variables alone in group 2, a pose and the landmark it sees first) it
  // returned a permutation with a variable twice. Renumbered by rank, in
  // the same order; valid numbers are passed on as they are.
  if (std::all_of(cmember_.begin(), cmember_.end(),
                  [n](int g) { return g >= 0 && g < n; })) {
    return;
  }
  std::vector<int> used(cmember_.begin(), cmember_.end());
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  for (int& g : cmember_) {
    g = static_cast<int>(std::lower_bound(used.begin(), used.end(), g) -
                         used.begin());
  }
}

void ConstrainedOrdering::Compute(int n,
                                  const std::vector<std::int32_t>& row_ptr,
                                  const std::vector<std::int32_t>& row_vars,
                                  const std::vector<std::int32_t>& group,
                                  std::vector<std::int32_t>* order) {
  const int n_row = static_cast<int>(row_ptr.size()) - 1;
  const int nnz = row_ptr.back();
  // CCOLAMD wants the transpose: for each variable (column), its factors.
  count_.assign(n + 1, 0);
  for (int k = 0; k < nnz; ++k) ++count_[row_vars[k] + 1];
  for (int i = 0; i < n; ++i) count_[i + 1] += count_[i];
  const std::size_t alen = ccolamd_recommended(nnz, n_row, n);
  if (alen == 0) throw Error(ErrorCode::kInternal, "ccolamd: bad sizes");
  a_.resize(alen);
  p_.assign(count_.begin(), count_.end());
  for (int r = 0; r < n_row; ++r) {
    for (int k = row_ptr[r]; k < row_ptr[r + 1]; ++k) {
      a_[count_[row_vars[k]]++] = r;
    }
  }
  cmember_.assign(group.begin(), group.begin() + n);
  CompactGroups(n);
  double knobs[CCOLAMD_KNOBS];
  int stats[CCOLAMD_STATS];
  ccolamd_set_defaults(knobs);
  if (!ccolamd(n_row, n, static_cast<int>(alen), a_.data(), p_.data(), knobs,
               stats, cmember_.data())) {
    throw Error(ErrorCode::kInternal,
                "ccolamd failed with status " + std::to_string(stats[3]));
  }
  order->assign(p_.begin(), p_.begin() + n);
}

}  // namespace sigmad
