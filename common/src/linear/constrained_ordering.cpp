#include "sigmad/linear/constrained_ordering.h"

#include <ccolamd.h>

#include <algorithm>

#include "sigmad/error.h"

namespace sigmad {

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
