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
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "sigmad/lie/se2.h"
#include "sigmad/util/growth.h"

namespace sigmad {

class Rng;

// One clique: a few scalars inline and one heap block for what grows with
// the separator (S, the cached marginal and the separator's slots), so that
// a chain's clique costs one allocation, not five (issue 16: the tree was
// ~390 bytes per pose in five allocations, now ~244 in one, with R and the
// marginal H as their upper triangles). Children form a list through the
// tree's cliques (first_child, next_sibling; see BayesTree::AddChild).
class Clique {
 public:
  static constexpr std::int32_t kNone = -1;
  using SMatrix = Eigen::Matrix<double, 3, Eigen::Dynamic>;

  Clique() = default;
  Clique(const Clique& other);
  Clique& operator=(const Clique& other);
  Clique(Clique&&) noexcept = default;
  Clique& operator=(Clique&&) noexcept = default;

  std::int32_t parent = kNone;
  std::int32_t first_child = kNone;
  std::int32_t next_sibling = kNone;

 private:
  std::uint16_t separator_size_ = 0;  // here, in the padding before R
 public:
  bool in_tree = false;
  Vector3 d = Vector3::Zero();

  // R, upper triangular: its six entries are what is kept (96 bytes a
  // clique inline, not 120).
  Matrix3 R() const {
    Matrix3 m;
    m << r_[0], r_[1], r_[3], 0.0, r_[2], r_[4], 0.0, 0.0, r_[5];
    return m;
  }
  // Takes the upper triangle of `upper`.
  void SetR(const Matrix3& upper) {
    r_ = {upper(0, 0), upper(0, 1), upper(1, 1),
          upper(0, 2), upper(1, 2), upper(2, 2)};
  }

  // Out of the tree, with no parent and no children (its conditional and
  // separator stay until it is eliminated again).
  void Unlink() {
    in_tree = false;
    parent = kNone;
    first_child = kNone;
  }

  // The separator's slots, ancestors first to last.
  std::span<const std::uint32_t> separator() const {
    return {SeparatorData(), separator_size_};
  }
  // The largest separator, in poses.
  static constexpr std::size_t kMaxSeparator = 0xffff;
  // Sets the separator; S and the marginal take its size (their values are
  // unset). The block is kept when the size does not change. Throws an
  // internal Error past kMaxSeparator poses (whose H alone would take 300 GB).
  void SetSeparator(std::span<const std::uint32_t> slots);
  // S: 3 x 3|separator|.
  Eigen::Map<SMatrix> S() { return {Doubles(), 3, Dim()}; }
  Eigen::Map<const SMatrix> S() const { return {Doubles(), 3, Dim()}; }
  // The marginal H (3|separator| square, symmetric; its upper triangle is
  // what is kept), element (i, j).
  double marginal_H(Eigen::Index i, Eigen::Index j) const {
    return MarginalH()[MarginalIndex(i, j)];
  }
  // H = H_ss − SᵀS (the Schur complement of the frontal pose), from the
  // front's separator block; S must be set first.
  template <typename Derived>
  void SetMarginalH(const Eigen::MatrixBase<Derived>& H_ss) {
    const auto s = S();
    for (Eigen::Index j = 0; j < Dim(); ++j) {
      for (Eigen::Index i = 0; i <= j; ++i) {
        MarginalH()[MarginalIndex(i, j)] = H_ss(i, j) - s.col(i).dot(s.col(j));
      }
    }
  }
  // The marginal r (3|separator|).
  Eigen::Map<Eigen::VectorXd> marginal_r() {
    return {Doubles() + 3 * Dim() + Packed(Dim()), Dim()};
  }
  Eigen::Map<const Eigen::VectorXd> marginal_r() const {
    return {Doubles() + 3 * Dim() + Packed(Dim()), Dim()};
  }

  // δf = R⁻¹ (d − S δs), with δs gathered from `delta` by slot.
  Vector3 Solve(const std::vector<Vector3>& delta) const;
  std::size_t HeapBytes() const { return BlockBytes(separator_size_); }

 private:
  Eigen::Index Dim() const {
    return 3 * static_cast<Eigen::Index>(separator_size_);
  }
  static Eigen::Index Packed(Eigen::Index n) { return n * (n + 1) / 2; }
  // The marginal H's upper triangle by column: (i, j), i ≤ j, at
  // j(j + 1)/2 + i.
  static Eigen::Index MarginalIndex(Eigen::Index i, Eigen::Index j) {
    return i <= j ? j * (j + 1) / 2 + i : i * (i + 1) / 2 + j;
  }
  double* MarginalH() { return Doubles() + 3 * Dim(); }
  const double* MarginalH() const { return Doubles() + 3 * Dim(); }
  // The block: S, H's upper triangle and r (doubles), then the slots. Bytes
  // from new[] hold objects of any type created in them (C++20 implicit
  // object creation), aligned for doubles. A chain's clique (k = 1): 18
  // doubles and a slot, 148 bytes (a 160-byte malloc chunk).
  static std::size_t DoublesBytes(std::size_t k) {
    const auto n = static_cast<Eigen::Index>(3 * k);
    return sizeof(double) * static_cast<std::size_t>(3 * n + Packed(n) + n);
  }
  static std::size_t BlockBytes(std::size_t k) {
    return DoublesBytes(k) + sizeof(std::uint32_t) * k;
  }
  double* Doubles() { return reinterpret_cast<double*>(block_.get()); }
  const double* Doubles() const {
    return reinterpret_cast<const double*>(block_.get());
  }
  std::uint32_t* SeparatorData() {
    return reinterpret_cast<std::uint32_t*>(block_.get() +
                                            DoublesBytes(separator_size_));
  }
  const std::uint32_t* SeparatorData() const {
    return reinterpret_cast<const std::uint32_t*>(
        block_.get() + DoublesBytes(separator_size_));
  }

  std::array<double, 6> r_ = {1.0, 0.0, 1.0, 0.0, 0.0, 1.0};  // R by column
  std::unique_ptr<std::byte[]> block_;
};

class BayesTree {
 public:
  std::size_t size() const { return cliques_.size(); }
  // Grows the storage to `n` slots (new ones out of the tree).
  void Resize(std::size_t n) { ResizeExactly(cliques_, n); }
  void Clear();

  Clique& clique(std::uint32_t slot) { return cliques_[slot]; }
  const Clique& clique(std::uint32_t slot) const { return cliques_[slot]; }
  const std::vector<std::uint32_t>& roots() const { return roots_; }
  std::vector<std::uint32_t>& mutable_roots() { return roots_; }
  // Puts `child` first in the children of `parent` (its next_sibling is
  // overwritten).
  void AddChild(std::uint32_t parent, std::uint32_t child) {
    cliques_[child].next_sibling = cliques_[parent].first_child;
    cliques_[parent].first_child = static_cast<std::int32_t>(child);
  }
  // Calls f(child) for every child of `slot`.
  template <typename F>
  void ForEachChild(std::uint32_t slot, F&& f) const {
    for (std::int32_t c = cliques_[slot].first_child; c != Clique::kNone;
         c = cliques_[c].next_sibling) {
      f(static_cast<std::uint32_t>(c));
    }
  }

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
