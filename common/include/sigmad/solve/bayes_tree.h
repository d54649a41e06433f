// The Bayes tree of the incremental smoother (Kaess et al., "The Bayes tree",
// 2010; iSAM2, IJRR 2012). Every clique holds one frontal pose (three scalar
// variables) — the elimination tree, a Bayes tree whose cliques are single
// variables — so a clique is named by the slot of its frontal pose.
//
// A clique's conditional is the Gaussian p(δf | δs) of its frontal tangent
// vector given its separator's, in square-root information form
//   R δf + S δs = d,   R upper triangular,
// and it caches the marginal information it passed to its parent,
//   H_marginal δs = r_marginal,
// which becomes an input factor when the clique is orphaned by an update.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "sigmad/lie/se2.h"

namespace sigmad {

class Rng;

struct Clique {
  static constexpr std::int32_t kNone = -1;

  std::int32_t parent = kNone;
  std::vector<std::uint32_t> separator;  // slots, ancestors first-to-last
  std::vector<std::uint32_t> children;
  Matrix3 R = Matrix3::Identity();
  Eigen::Matrix<double, 3, Eigen::Dynamic> S;  // 3 x 3|separator|
  Vector3 d = Vector3::Zero();
  Eigen::MatrixXd marginal_H;  // 3|separator| square
  Eigen::VectorXd marginal_r;
  bool in_tree = false;

  // δf = R⁻¹ (d − S δs), with δs gathered from `delta` by slot.
  Vector3 Solve(const std::vector<Vector3>& delta) const;
};

class BayesTree {
 public:
  std::size_t size() const { return cliques_.size(); }
  // Grows the storage to `n` slots (new ones out of the tree).
  void Resize(std::size_t n) { cliques_.resize(n); }
  void Clear();

  Clique& clique(std::uint32_t slot) { return cliques_[slot]; }
  const Clique& clique(std::uint32_t slot) const { return cliques_[slot]; }
  const std::vector<std::uint32_t>& roots() const { return roots_; }
  std::vector<std::uint32_t>& mutable_roots() { return roots_; }

  // Full back-substitution δ = R⁻¹ d from the roots down.
  void BackSubstitute(std::vector<Vector3>* delta) const;
  // The 3x3 covariance of the tangent vector of pose `slot` under the
  // Gaussian with information RᵀR: Σ = Yᵀ Y with Y = R⁻ᵀ E_slot, one
  // forward-substitution along the path from the clique to its root,
  // O(depth · separator size).
  Matrix3 MarginalCovariance(std::uint32_t slot) const;
  // Every slot's marginal covariance (zero for slots out of the tree) in one
  // top-down pass, O(Σ separator³) in all: for many poses at once.
  std::vector<Matrix3> MarginalCovariances() const;
  // z = R⁻¹ ε with ε ~ N(0, I): a draw from N(0, (RᵀR)⁻¹) per slot.
  void SampleZeroMean(Rng& rng, std::vector<Vector3>* z) const;
  // Solves RᵀR x = b in place (b and x by slot): the adjoint solve.
  void SolveInformation(std::vector<Vector3>* b) const;

  // Heap bytes held by the cliques (capacities).
  std::size_t MemoryBytes() const;

  // Cliques in an order where every parent precedes its children.
  std::vector<std::uint32_t> TopDownOrder() const;

 private:
  std::vector<Clique> cliques_;
  std::vector<std::uint32_t> roots_;
};

}  // namespace sigmad
