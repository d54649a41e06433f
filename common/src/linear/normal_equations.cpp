#include "sigmad/linear/normal_equations.h"

#include <algorithm>
#include <utility>

#include "sigmad/graph/factor_linearization.h"

namespace sigmad {
namespace {

// Adds the 3x3 block m at block column c of the CSC Hessian h, from row
// row_offset of that column on (its row slot r ≤ c); on the diagonal only
// the upper triangle is stored.
void AddBlock(double* h, const int* col_ptr, std::uint32_t c,
              std::uint32_t row_offset, const Matrix3& m, bool diagonal) {
  for (int j = 0; j < 3; ++j) {
    double* column = h + col_ptr[3 * c + j] + row_offset;
    const int rows = diagonal ? j + 1 : 3;
    for (int i = 0; i < rows; ++i) column[i] += m(i, j);
  }
}

}  // namespace

NormalEquations::NormalEquations(const FactorGraph& graph,
                                 const Values& values) {
  const std::size_t n = values.size();
  // Row blocks above the diagonal of each block column.
  std::vector<std::vector<std::uint32_t>> above(n);
  factor_slots_.resize(graph.size());
  for (std::size_t i = 0; i < graph.size(); ++i) {
    const Factor& f = graph[i];
    FactorSlots& s = factor_slots_[i];
    s.slot[0] = static_cast<std::uint32_t>(values.Slot(f.keys[0]));
    s.slot[1] = f.arity() == 2
                    ? static_cast<std::uint32_t>(values.Slot(f.keys[1]))
                    : s.slot[0];
    if (f.arity() == 2) {
      const auto [lo, hi] = std::minmax(s.slot[0], s.slot[1]);
      above[hi].push_back(lo);
    }
  }
  for (auto& rows : above) {
    std::sort(rows.begin(), rows.end());
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  }

  // Column 3b + c holds the 3 rows of each block above, then rows 3b..3b+c.
  const Eigen::Index dim = static_cast<Eigen::Index>(3 * n);
  std::vector<int> col_ptr(dim + 1, 0);
  for (std::size_t b = 0; b < n; ++b) {
    for (int c = 0; c < 3; ++c) {
      const std::size_t col = 3 * b + c;
      col_ptr[col + 1] =
          col_ptr[col] + static_cast<int>(3 * above[b].size()) + c + 1;
    }
  }
  std::vector<int> row_index(col_ptr.back());
  diagonal_index_.resize(dim);
  for (std::size_t b = 0; b < n; ++b) {
    for (int c = 0; c < 3; ++c) {
      int k = col_ptr[3 * b + c];
      for (std::uint32_t r : above[b]) {
        for (int rr = 0; rr < 3; ++rr)
          row_index[k++] = static_cast<int>(3 * r + rr);
      }
      for (int rr = 0; rr <= c; ++rr)
        row_index[k++] = static_cast<int>(3 * b + rr);
      diagonal_index_[3 * b + c] = k - 1;
    }
  }
  for (std::size_t i = 0; i < graph.size(); ++i) {
    FactorSlots& s = factor_slots_[i];
    s.block_row[0] = static_cast<std::uint32_t>(3 * above[s.slot[0]].size());
    s.block_row[1] = static_cast<std::uint32_t>(3 * above[s.slot[1]].size());
    if (s.slot[0] != s.slot[1]) {
      const auto [lo, hi] = std::minmax(s.slot[0], s.slot[1]);
      const auto& rows = above[hi];
      const auto it = std::lower_bound(rows.begin(), rows.end(), lo);
      s.block_row[2] = static_cast<std::uint32_t>(3 * (it - rows.begin()));
    } else {
      s.block_row[2] = 0;
    }
  }

  hessian_.resize(dim, dim);
  hessian_.resizeNonZeros(static_cast<Eigen::Index>(row_index.size()));
  std::copy(col_ptr.begin(), col_ptr.end(), hessian_.outerIndexPtr());
  std::copy(row_index.begin(), row_index.end(), hessian_.innerIndexPtr());
  std::fill_n(hessian_.valuePtr(), row_index.size(), 0.0);
  gradient_.setZero(dim);
}

double NormalEquations::Assemble(const FactorGraph& graph,
                                 const Values& values) {
  double* h = hessian_.valuePtr();
  const int* col_ptr = hessian_.outerIndexPtr();
  std::fill_n(h, hessian_.nonZeros(), 0.0);
  gradient_.setZero();
  double error = 0.0;

  for (std::size_t k = 0; k < graph.size(); ++k) {
    const Factor& f = graph[k];
    const FactorSlots& s = factor_slots_[k];
    const SE2& x0 = values.pose_at_slot(s.slot[0]);
    const bool binary = f.arity() == 2;
    const WhitenedFactor w = LinearizeFactor(
        f, x0, binary ? &values.pose_at_slot(s.slot[1]) : nullptr);
    const Vector3& b = w.b;
    error += w.cost;
    const Matrix3& A0 = w.A0;
    gradient_.segment<3>(3 * s.slot[0]) += A0.transpose() * b;
    AddBlock(h, col_ptr, s.slot[0], s.block_row[0], A0.transpose() * A0, true);
    if (binary) {
      const Matrix3& A1 = w.A1;
      gradient_.segment<3>(3 * s.slot[1]) += A1.transpose() * b;
      AddBlock(h, col_ptr, s.slot[1], s.block_row[1], A1.transpose() * A1,
               true);
      if (s.slot[0] < s.slot[1]) {
        AddBlock(h, col_ptr, s.slot[1], s.block_row[2], A0.transpose() * A1,
                 false);
      } else {
        AddBlock(h, col_ptr, s.slot[0], s.block_row[2], A1.transpose() * A0,
                 false);
      }
    }
  }
  return error;
}

void NormalEquations::AddFactorBlocks(const FactorSlots& s, bool binary,
                                      const Matrix3& H00, const Matrix3& H11,
                                      const Matrix3& H01) {
  double* h = hessian_.valuePtr();
  const int* col_ptr = hessian_.outerIndexPtr();
  AddBlock(h, col_ptr, s.slot[0], s.block_row[0], H00, true);
  if (!binary) return;
  AddBlock(h, col_ptr, s.slot[1], s.block_row[1], H11, true);
  if (s.slot[0] < s.slot[1]) {
    AddBlock(h, col_ptr, s.slot[1], s.block_row[2], H01, false);
  } else {
    AddBlock(h, col_ptr, s.slot[0], s.block_row[2], H01.transpose(), false);
  }
}

double NormalEquations::AssembleExactHessian(const FactorGraph& graph,
                                             const Values& values,
                                             double step) {
  std::fill_n(hessian_.valuePtr(), hessian_.nonZeros(), 0.0);
  gradient_.setZero();
  double error = 0.0;
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  for (std::size_t k = 0; k < graph.size(); ++k) {
    const Factor& f = graph[k];
    const FactorSlots& s = factor_slots_[k];
    const bool binary = f.arity() == 2;
    // The factor's gradient [A0ᵀb; A1ᵀb] at (x0, x1): exact, robust kernel
    // included, so its differences give the exact Hessian.
    auto local_gradient = [&](const SE2& x0, const SE2& x1, double* err) {
      return FactorCostGradient(f, x0, binary ? &x1 : nullptr, err);
    };
    const SE2& x0 = values.pose_at_slot(s.slot[0]);
    const SE2& x1 = binary ? values.pose_at_slot(s.slot[1]) : x0;
    double e = 0.0;
    const Vector6 g = local_gradient(x0, x1, &e);
    error += e;
    gradient_.segment<3>(3 * s.slot[0]) += g.head<3>();
    if (binary) gradient_.segment<3>(3 * s.slot[1]) += g.tail<3>();
    Matrix6 M = Matrix6::Zero();
    const int columns = binary ? 6 : 3;
    for (int c = 0; c < columns; ++c) {
      Vector3 d = Vector3::Zero();
      d[c % 3] = step;
      const bool first = c < 3;
      const Vector6 plus = first ? local_gradient(x0.Retract(d), x1, nullptr)
                                 : local_gradient(x0, x1.Retract(d), nullptr);
      const Vector6 minus = first ? local_gradient(x0.Retract(-d), x1, nullptr)
                                  : local_gradient(x0, x1.Retract(-d), nullptr);
      M.col(c) = (plus - minus) / (2.0 * step);
    }
    const Matrix6 sym = 0.5 * (M + M.transpose());
    AddFactorBlocks(s, binary, sym.topLeftCorner<3, 3>(),
                    sym.bottomRightCorner<3, 3>(), sym.topRightCorner<3, 3>());
  }
  return error;
}

void NormalEquations::Damped(double lambda, double min_diagonal,
                             Eigen::SparseMatrix<double>* damped) const {
  if (damped->nonZeros() != hessian_.nonZeros() ||
      damped->rows() != hessian_.rows()) {
    *damped = hessian_;
  } else {
    std::copy_n(hessian_.valuePtr(), hessian_.nonZeros(), damped->valuePtr());
  }
  double* values = damped->valuePtr();
  const double* h = hessian_.valuePtr();
  for (int index : diagonal_index_) {
    values[index] += lambda * std::max(h[index], min_diagonal);
  }
}

double NormalEquations::QuadraticForm(const Eigen::VectorXd& delta) const {
  // H is stored as its upper triangle: δᵀHδ = Σ_diag + 2 Σ_upper.
  const double* h = hessian_.valuePtr();
  const int* col_ptr = hessian_.outerIndexPtr();
  const int* row = hessian_.innerIndexPtr();
  double total = 0.0;
  for (Eigen::Index c = 0; c < hessian_.cols(); ++c) {
    for (int k = col_ptr[c]; k < col_ptr[c + 1]; ++k) {
      const double term = h[k] * delta[row[k]] * delta[c];
      total += row[k] == c ? term : 2.0 * term;
    }
  }
  return total;
}

}  // namespace sigmad
