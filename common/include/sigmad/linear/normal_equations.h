// The Gauss-Newton normal equations of a factor graph linearized at Values:
// H = Σ Aᵢᵀ Aᵢ and g = Σ Aᵢᵀ bᵢ with the whitened Jacobians Aᵢ = Σᵢ^{-1/2} Jᵢ
// and errors bᵢ = Σᵢ^{-1/2} eᵢ, so that the step δ = -H⁻¹ g minimizes the
// linearized 0.5 Σ ‖bᵢ + Aᵢ δ‖². Slot s owns dim(s) columns from offset(s)
// (3s..3s+2 while every variable is an SE(2) pose; DESIGN.md §3a). H is
// kept as its upper triangle in compressed columns whose pattern is built
// once; Assemble refills the values in place.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cstdint>
#include <vector>

#include "sigmad/graph/factor_graph.h"
#include "sigmad/graph/values.h"

namespace sigmad {

class NormalEquations {
 public:
  // Builds the pattern of H for the graph over the slots of `values`.
  // Throws NotFoundError if a factor's key has no value, InvalidArgumentError
  // if it joins variables of kinds it does not take.
  NormalEquations(const FactorGraph& graph, const Values& values);

  // Linearizes every factor at `values` (same graph and slots as at
  // construction) and returns the error 0.5 Σ ‖bᵢ‖².
  double Assemble(const FactorGraph& graph, const Values& values);

  // The exact Hessian of 0.5 Σ ‖bᵢ‖² in place of the Gauss-Newton JᵀWJ: the
  // derivative of each factor's analytic gradient Aᵢᵀbᵢ with respect to right
  // perturbations of its poses, by central differences of step `step`,
  // symmetrized. It adds the second-order terms Σ bᵢ ∇²bᵢ that Gauss-Newton
  // drops (needed by the implicit function theorem). Returns the error.
  // SE(2) and SE(3) poses and 2D points (a bearing_range's landmark,
  // perturbed by translation); throws InvalidArgumentError naming any other
  // kind.
  double AssembleExactHessian(const FactorGraph& graph, const Values& values,
                              double step = 1e-5);

  const Eigen::SparseMatrix<double>& hessian() const { return hessian_; }
  const Eigen::VectorXd& gradient() const { return gradient_; }
  // H + λ diag(max(diag H, min_diagonal)) into `damped`, which keeps H's
  // pattern (Levenberg-Marquardt with Marquardt's scaling).
  void Damped(double lambda, double min_diagonal,
              Eigen::SparseMatrix<double>* damped) const;
  // δᵀ H δ, for the model's predicted decrease.
  double QuadraticForm(const Eigen::VectorXd& delta) const;

  // The first column of slot s, and the slot of column c.
  std::size_t offset(std::size_t s) const { return offset_[s]; }
  std::size_t SlotOfColumn(Eigen::Index column) const;

 private:
  // Where a factor writes into H: slots and, per block, the offset of its
  // first entry within each of the block's columns.
  struct FactorSlots {
    std::uint32_t slot[2];
    std::uint32_t block_row[3];  // (0,0), (1,1), (lo,hi) row offset in column
  };

  // The construction's steps: each factor's slots (and its kinds checked),
  // returning the row blocks above the diagonal of each block column; H's
  // pattern; where each factor's blocks start in their columns.
  std::vector<std::vector<std::uint32_t>> CollectFactorSlots(
      const FactorGraph& graph, const Values& values);
  void BuildPattern(const std::vector<std::vector<std::uint32_t>>& above,
                    const std::vector<std::uint32_t>& rows_above);
  void SetBlockRows(const std::vector<std::vector<std::uint32_t>>& above,
                    const std::vector<std::uint32_t>& rows_above);

  // Adds factor f's exact gradient and Hessian blocks at (x0, x1), poses of
  // either space (SE2 or SE3), its second variable of dimension D1 (2: a
  // point held as an SE(2) pose without rotation); returns its error.
  template <typename Pose, int D1>
  double AddExactFactor(const Factor& f, const FactorSlots& s, const Pose& x0,
                        const Pose& x1, double step);
  // Adds factor k's linearized blocks w (WhitenedBlocks of any sizes).
  template <typename Blocks>
  void AddLinearized(const FactorSlots& s, bool binary, const Blocks& w);

  std::vector<std::uint32_t> offset_;  // by slot, and the total last

  std::vector<FactorSlots> factor_slots_;
  std::vector<int> diagonal_index_;  // value index of H(k, k)
  Eigen::SparseMatrix<double> hessian_;
  Eigen::VectorXd gradient_;
};

}  // namespace sigmad
