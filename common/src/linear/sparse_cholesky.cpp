#include "sigmad/linear/sparse_cholesky.h"

#include <cholmod.h>

#include "sigmad/error.h"

namespace sigmad {
namespace {

// A non-owning cholmod_sparse view of an Eigen upper triangle.
cholmod_sparse View(const Eigen::SparseMatrix<double>& upper) {
  static_assert(sizeof(Eigen::SparseMatrix<double>::StorageIndex) ==
                sizeof(int));
  cholmod_sparse a{};
  a.nrow = static_cast<std::size_t>(upper.rows());
  a.ncol = static_cast<std::size_t>(upper.cols());
  a.nzmax = static_cast<std::size_t>(upper.nonZeros());
  a.p = const_cast<int*>(upper.outerIndexPtr());
  a.i = const_cast<int*>(upper.innerIndexPtr());
  a.x = const_cast<double*>(upper.valuePtr());
  a.stype = 1;  // symmetric, upper triangle stored
  a.itype = CHOLMOD_INT;
  a.xtype = CHOLMOD_REAL;
  a.dtype = CHOLMOD_DOUBLE;
  a.sorted = 1;
  a.packed = 1;
  return a;
}

}  // namespace

struct SparseCholesky::Cholmod {
  cholmod_common common;
  cholmod_factor* factor = nullptr;

  Cholmod() {
    cholmod_start(&common);
    common.supernodal = CHOLMOD_SUPERNODAL;
    common.nmethods = 1;
    common.method[0].ordering = CHOLMOD_AMD;
    common.postorder = 1;
    common.print = 0;
    common.error_handler = nullptr;
    common.quick_return_if_not_posdef = 1;
  }
  ~Cholmod() {
    if (factor) cholmod_free_factor(&factor, &common);
    cholmod_finish(&common);
  }
  Cholmod(const Cholmod&) = delete;
  Cholmod& operator=(const Cholmod&) = delete;
};

SparseCholesky::SparseCholesky() : cholmod_(std::make_unique<Cholmod>()) {}
SparseCholesky::~SparseCholesky() = default;
SparseCholesky::SparseCholesky(SparseCholesky&&) noexcept = default;
SparseCholesky& SparseCholesky::operator=(SparseCholesky&&) noexcept = default;

bool SparseCholesky::analyzed() const { return cholmod_->factor != nullptr; }

void SparseCholesky::Analyze(const Eigen::SparseMatrix<double>& upper) {
  if (cholmod_->factor)
    cholmod_free_factor(&cholmod_->factor, &cholmod_->common);
  cholmod_sparse a = View(upper);
  cholmod_->factor = cholmod_analyze(&a, &cholmod_->common);
  if (!cholmod_->factor) {
    throw Error(ErrorCode::kInternal,
                "CHOLMOD analysis failed (status " +
                    std::to_string(cholmod_->common.status) + ")");
  }
}

bool SparseCholesky::Factorize(const Eigen::SparseMatrix<double>& upper) {
  if (!cholmod_->factor) Analyze(upper);
  cholmod_sparse a = View(upper);
  cholmod_factorize(&a, cholmod_->factor, &cholmod_->common);
  cholmod_factor* l = cholmod_->factor;
  if (cholmod_->common.status == CHOLMOD_NOT_POSDEF || l->minor < l->n) {
    // minor is a position in CHOLMOD's permuted order.
    const int* perm = static_cast<const int*>(l->Perm);
    failed_column_ =
        perm ? perm[l->minor] : static_cast<Eigen::Index>(l->minor);
    return false;
  }
  if (cholmod_->common.status < CHOLMOD_OK) {
    throw Error(ErrorCode::kInternal,
                "CHOLMOD factorization failed (status " +
                    std::to_string(cholmod_->common.status) + ")");
  }
  failed_column_ = -1;
  return true;
}

Eigen::VectorXd SparseCholesky::Solve(const Eigen::VectorXd& b) {
  cholmod_dense rhs{};
  rhs.nrow = static_cast<std::size_t>(b.size());
  rhs.ncol = 1;
  rhs.nzmax = rhs.nrow;
  rhs.d = rhs.nrow;
  rhs.x = const_cast<double*>(b.data());
  rhs.xtype = CHOLMOD_REAL;
  rhs.dtype = CHOLMOD_DOUBLE;
  cholmod_dense* x =
      cholmod_solve(CHOLMOD_A, cholmod_->factor, &rhs, &cholmod_->common);
  if (!x) {
    throw Error(ErrorCode::kInternal, "CHOLMOD solve failed");
  }
  Eigen::VectorXd out =
      Eigen::Map<const Eigen::VectorXd>(static_cast<double*>(x->x), b.size());
  cholmod_free_dense(&x, &cholmod_->common);
  return out;
}

}  // namespace sigmad
