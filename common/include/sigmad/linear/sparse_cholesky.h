// Sparse Cholesky factorization of a symmetric positive definite matrix by
// CHOLMOD (supernodal, AMD fill-reducing ordering), behind RAII. The pattern
// is analysed once; Factorize refactors new values of the same pattern.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>

namespace sigmad {

class SparseCholesky {
 public:
  SparseCholesky();
  ~SparseCholesky();
  SparseCholesky(SparseCholesky&&) noexcept;
  SparseCholesky& operator=(SparseCholesky&&) noexcept;
  SparseCholesky(const SparseCholesky&) = delete;
  SparseCholesky& operator=(const SparseCholesky&) = delete;

  // `upper` is the upper triangle of the matrix, compressed and sorted. The
  // matrix must keep this pattern in later Factorize calls.
  void Analyze(const Eigen::SparseMatrix<double>& upper);
  bool analyzed() const;
  // Numeric factorization. False when the matrix is not positive definite;
  // failed_column() then names the first column (in the caller's order)
  // whose pivot was not positive.
  bool Factorize(const Eigen::SparseMatrix<double>& upper);
  Eigen::Index failed_column() const { return failed_column_; }
  // x with A x = b, after a successful Factorize.
  Eigen::VectorXd Solve(const Eigen::VectorXd& b);

 private:
  struct Cholmod;
  std::unique_ptr<Cholmod> cholmod_;
  Eigen::Index failed_column_ = -1;
};

}  // namespace sigmad
