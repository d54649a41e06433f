#include "sigmad/linear/sparse_cholesky.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

namespace sigmad {
namespace {

Eigen::SparseMatrix<double> UpperOf(const Eigen::MatrixXd& dense) {
  Eigen::SparseMatrix<double> upper =
      dense.triangularView<Eigen::Upper>().toDenseMatrix().sparseView();
  upper.makeCompressed();
  return upper;
}

TEST(SparseCholesky, SolvesASpdSystemAndRefactors) {
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(6, 6);
  for (int i = 0; i < 6; ++i) {
    M(i, i) = 4.0 + i;
    if (i + 1 < 6) M(i, i + 1) = M(i + 1, i) = -1.0;
  }
  M(0, 5) = M(5, 0) = 0.5;
  SparseCholesky chol;
  ASSERT_TRUE(chol.Factorize(UpperOf(M)));
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(6, 1, 6);
  EXPECT_LT((M * chol.Solve(b) - b).norm(), 1e-12);

  // Same pattern, new values.
  Eigen::MatrixXd M2 = M;
  M2.diagonal() *= 3.0;
  ASSERT_TRUE(chol.Factorize(UpperOf(M2)));
  EXPECT_LT((M2 * chol.Solve(b) - b).norm(), 1e-12);
}

TEST(SparseCholesky, ReportsTheFailedColumnWhenNotPositiveDefinite) {
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(5, 5);
  M(3, 3) = 0.0;
  M(2, 3) = M(3, 2) = 0.0;
  SparseCholesky chol;
  EXPECT_FALSE(chol.Factorize(UpperOf(M)));
  EXPECT_EQ(chol.failed_column(), 3);
}

TEST(SparseCholesky, IsMovable) {
  SparseCholesky a;
  Eigen::MatrixXd M = 2.0 * Eigen::MatrixXd::Identity(3, 3);
  ASSERT_TRUE(a.Factorize(UpperOf(M)));
  SparseCholesky b = std::move(a);
  EXPECT_NEAR(b.Solve(Eigen::Vector3d(2, 4, 6))[1], 2.0, 1e-15);
}

}  // namespace
}  // namespace sigmad
