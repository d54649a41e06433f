// The Bayes tree of the incremental smoother (Kaess et al., "The Bayes tree",
// 2010; iSAM2, IJRR 2012). Every clique holds one frontal variable (a pose:
// three scalars in 2D, six in 3D; a landmark: two or three) — the
// elimination tree, a Bayes tree whose cliques are single variables — so a
// clique is named by the slot of its frontal variable.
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
#include <type_traits>
#include <vector>

#include "sigmad/graph/values.h"
#include "sigmad/lie/se2.h"
#include "sigmad/linear/with_block_dim.h"
#include "sigmad/util/growth.h"

namespace sigmad {

class Rng;

// The tangent layout of a graph of SE(2) poses only (Values::all_poses()):
// slot s at 3s, every clique compact. Clique operations templated on the
// layout compile, for it, to the fixed 3×3 code with no branch on kinds
// (the wildfire visits every clique of the top on every update).
struct PoseGraphLayout {
  static std::size_t offset(std::size_t slot) { return 3 * slot; }
  static int dim(std::size_t) { return 3; }
};
template <typename Layout>
inline constexpr bool kAllCompact = std::is_same_v<Layout, PoseGraphLayout>;

// One clique: a few scalars inline and one heap block for what grows with
// the separator (S, the cached marginal and the separator's slots), so that
// a chain's clique costs one allocation, not five (issue 16: the tree was
// ~390 bytes per pose in five allocations, now ~244 in one, with R and the
// marginal H as their upper triangles). Children form a list through the
// tree's cliques (first_child, next_sibling; see BayesTree::AddChild).
//
// Variables of several kinds (DESIGN.md §3a): the frontal variable has D
// tangent dimensions (2, 3 or 6) and S one column block per separator
// variable, of its dimension. Two layouts hold that:
//  - compact, the 2D path's: D = 3 over separator variables of dimension 3;
//    R and d inline, the block S | H | r | slots (96 bytes inline, as ever);
//  - general, every other clique: the block starts with the separator's
//    dimension, then R (D×D, by column), d, S, H, r and the slots; the
//    inline R and d are unused.
// Accessors take D as a template argument (WithFrontalDim dispatches), so
// that the compact layout runs the fixed 3×3 code it always ran.
class Clique {
 public:
  static constexpr std::int32_t kNone = -1;
  template <int D>
  using SMatrix = Eigen::Matrix<double, D, Eigen::Dynamic>;
  template <int D>
  using RMatrix = Eigen::Matrix<double, D, D>;
  template <int D>
  using DVector = Eigen::Matrix<double, D, 1>;

  Clique() = default;
  Clique(const Clique& other);
  Clique& operator=(const Clique& other);
  Clique(Clique&&) noexcept = default;
  Clique& operator=(Clique&&) noexcept = default;

  std::int32_t parent = kNone;
  std::int32_t first_child = kNone;
  std::int32_t next_sibling = kNone;

 private:
  std::uint16_t separator_size_ = 0;  // here, in the padding before d
 public:
  bool in_tree = false;

 private:
  std::uint8_t general_dim_ = 0;  // 0: compact; else D (general layout)

 public:
  bool compact() const { return general_dim_ == 0; }
  int frontal_dim() const { return compact() ? 3 : general_dim_; }
  // Columns of S: the separator variables' dimensions summed.
  Eigen::Index separator_dim() const {
    return compact() ? 3 * static_cast<Eigen::Index>(separator_size_)
                     : static_cast<Eigen::Index>(Header() & kHeaderDimMask);
  }
  // Calls f(BlockDim<D>{}) with D = frontal_dim().
  template <typename F>
  decltype(auto) WithFrontalDim(F&& f) const {
    if (compact()) return f(BlockDim<3>{});
    return WithBlockDim(general_dim_, std::forward<F>(f));
  }
  // Calls f(k, column, BlockDim<w>{}) for separator variable k, its first
  // column in S and its dimension w (from `layout`, the variables by slot).
  template <typename Layout, typename F>
  void ForEachSeparatorBlock(const Layout& layout, F&& f) const {
    const std::span<const std::uint32_t> sep = separator();
    if (kAllCompact<Layout> || compact()) {
      for (std::size_t k = 0; k < sep.size(); ++k) {
        f(k, static_cast<Eigen::Index>(3 * k), BlockDim<3>{});
      }
      return;
    }
    Eigen::Index column = 0;
    for (std::size_t k = 0; k < sep.size(); ++k) {
      const int w = layout.dim(sep[k]);
      WithBlockDim(w, [&](auto width) { f(k, column, width); });
      column += w;
    }
  }

  // R, upper triangular (D = frontal_dim()).
  template <int D>
  RMatrix<D> R() const {
    if constexpr (D == 3) {
      if (compact()) return CompactR();
    }
    return Eigen::Map<const RMatrix<D>>(GeneralR());
  }
  // Takes the upper triangle of `upper`; the separator must be set first.
  template <int D>
  void SetR(const RMatrix<D>& upper) {
    if constexpr (D == 3) {
      if (compact()) {
        r_ = {upper(0, 0), upper(0, 1), upper(1, 1),
              upper(0, 2), upper(1, 2), upper(2, 2)};
        return;
      }
    }
    Eigen::Map<RMatrix<D>> r(GeneralR());
    r = upper.template triangularView<Eigen::Upper>();
  }
  template <int D>
  Eigen::Map<const DVector<D>> d() const {
    return Eigen::Map<const DVector<D>>(compact() ? d_.data() : GeneralD());
  }
  template <int D>
  Eigen::Map<DVector<D>> d() {
    return Eigen::Map<DVector<D>>(compact() ? d_.data() : GeneralD());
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
  // The largest separator, in variables.
  static constexpr std::size_t kMaxSeparator = 0xffff;
  // Sets the separator (slots of `layout`) of a frontal variable of
  // dimension `frontal_dim`; R, d, S and the marginal take their sizes
  // (their values are unset), in the compact layout when the frontal and
  // every separator variable have dimension 3. The block is kept when the
  // sizes do not change. Throws an internal Error past kMaxSeparator
  // variables (whose H alone would take 300 GB).
  void SetSeparator(std::span<const std::uint32_t> slots, const Values& layout,
                    int frontal_dim);
  // No separator, R = I, d = 0, the compact layout (a clique not yet
  // eliminated).
  void ClearConditional();
  // S: D x separator_dim().
  template <int D>
  Eigen::Map<SMatrix<D>> S() {
    return {SData(), D, separator_dim()};
  }
  template <int D>
  Eigen::Map<const SMatrix<D>> S() const {
    return {SData(), D, separator_dim()};
  }
  // The marginal H (separator_dim() square, symmetric; its upper triangle
  // is what is kept), element (i, j).
  double marginal_H(Eigen::Index i, Eigen::Index j) const {
    return MarginalH()[MarginalIndex(i, j)];
  }
  // H = H_ss − SᵀS (the Schur complement of the frontal variable), from the
  // front's separator block; S must be set first.
  template <int D, typename Derived>
  void SetMarginalH(const Eigen::MatrixBase<Derived>& H_ss) {
    const auto s = S<D>();
    for (Eigen::Index j = 0; j < separator_dim(); ++j) {
      for (Eigen::Index i = 0; i <= j; ++i) {
        MarginalH()[MarginalIndex(i, j)] = H_ss(i, j) - s.col(i).dot(s.col(j));
      }
    }
  }
  // Column j of the marginal H's upper triangle: its entries (0..j, j), in
  // turn.
  const double* marginal_H_column(Eigen::Index j) const {
    return MarginalH() + Packed(j);
  }
  // H from the upper triangle of the separator_dim() square matrix at
  // `upper` (by column, columns `stride` apart): the Schur complement
  // computed in place in a front, copied column by column into the packed
  // upper triangle (a contiguous run on both sides).
  void SetMarginalHFromUpper(const double* upper, Eigen::Index stride);
  // The marginal r (separator_dim()).
  Eigen::Map<Eigen::VectorXd> marginal_r() {
    return {MarginalH() + Packed(separator_dim()), separator_dim()};
  }
  Eigen::Map<const Eigen::VectorXd> marginal_r() const {
    return {MarginalH() + Packed(separator_dim()), separator_dim()};
  }

  // R⁻¹ (c − S xₛ), with xₛ gathered from `x` (a tangent vector over every
  // slot of `layout`, slot s's entries at layout.offset(s)).
  template <int D, typename Layout>
  DVector<D> SolveFor(const Layout& layout, DVector<D> c,
                      const double* x) const {
    const std::span<const std::uint32_t> sep = separator();
    if constexpr (kAllCompact<Layout>) {
      const Eigen::Map<const SMatrix<3>> s(Doubles(), 3, 3 * sep.size());
      for (std::size_t k = 0; k < sep.size(); ++k) {
        c.noalias() -= s.template middleCols<3>(3 * k) *
                       Eigen::Map<const Vector3>(x + 3 * sep[k]);
      }
      return CompactR().template triangularView<Eigen::Upper>().solve(c);
    } else {
      const auto s = S<D>();
      ForEachSeparatorBlock(layout, [&](std::size_t k, Eigen::Index column,
                                        auto width) {
        constexpr int W = decltype(width)::value;
        c.noalias() -= s.template middleCols<W>(column) *
                       Eigen::Map<const DVector<W>>(x + layout.offset(sep[k]));
      });
      return R<D>().template triangularView<Eigen::Upper>().solve(c);
    }
  }
  // δf = R⁻¹ (d − S δs): the frontal variable's back-substitution.
  template <int D, typename Layout>
  DVector<D> Solve(const Layout& layout, const double* delta) const {
    if constexpr (kAllCompact<Layout>) {
      return SolveFor<D>(layout, d_, delta);
    } else {
      return SolveFor<D>(layout, d<D>(), delta);
    }
  }
  std::size_t HeapBytes() const {
    if (!compact()) return 8 * static_cast<std::size_t>(Header() >> 32);
    return BlockBytes(general_dim_, separator_dim(), separator_size_);
  }

 private:
  Matrix3 CompactR() const {
    Matrix3 m;
    m << r_[0], r_[1], r_[3], 0.0, r_[2], r_[4], 0.0, 0.0, r_[5];
    return m;
  }
  static Eigen::Index Packed(Eigen::Index n) { return n * (n + 1) / 2; }
  // SetSeparator's general layout: sizes D = `general`, separator_dim `m`,
  // `k` variables, in the block kept or a new one.
  void SetGeneralSizes(int general, Eigen::Index m, std::size_t k);
  // The marginal H's upper triangle by column: (i, j), i ≤ j, at
  // j(j + 1)/2 + i.
  static Eigen::Index MarginalIndex(Eigen::Index i, Eigen::Index j) {
    return i <= j ? j * (j + 1) / 2 + i : i * (i + 1) / 2 + j;
  }
  // The block: [the general layout's header: 8 bytes, separator_dim in the
  // low 32 bits and the block's size in 8-byte words in the high 32, R, d]
  // S, H's upper triangle and r (doubles), then the slots. A general block
  // is kept while it holds the sizes a re-elimination gives (SE(3) fronts'
  // separators change by a few poses at every update; reallocating the
  // marginal's hundreds of kilobytes each time faulted fresh pages in). Bytes
  // from new[] hold objects of any type created in them (C++20 implicit object
  // creation), aligned for doubles. A chain's compact clique (k = 1): 18
  // doubles and a slot, 148 bytes (a 160-byte malloc chunk).
  static std::size_t DoublesBytes(int general_dim, Eigen::Index m) {
    const Eigen::Index f = general_dim;  // 0 for the compact layout
    const Eigen::Index rows = general_dim == 0 ? 3 : f;
    const Eigen::Index header = general_dim == 0 ? 0 : 1 + f * f + f;
    return sizeof(double) *
           static_cast<std::size_t>(header + rows * m + Packed(m) + m);
  }
  static std::size_t BlockBytes(int general_dim, Eigen::Index m,
                                std::size_t k) {
    if (general_dim == 0 && k == 0) return 0;
    return DoublesBytes(general_dim, m) + sizeof(std::uint32_t) * k;
  }
  double* Doubles() { return reinterpret_cast<double*>(block_.get()); }
  const double* Doubles() const {
    return reinterpret_cast<const double*>(block_.get());
  }
  static constexpr std::uint64_t kHeaderDimMask = 0xffffffffu;
  std::uint64_t Header() const {
    return *reinterpret_cast<const std::uint64_t*>(block_.get());
  }
  const double* GeneralR() const { return Doubles() + 1; }
  double* GeneralR() { return Doubles() + 1; }
  const double* GeneralD() const {
    return Doubles() + 1 + general_dim_ * general_dim_;
  }
  double* GeneralD() { return Doubles() + 1 + general_dim_ * general_dim_; }
  // S's first entry: after the general header, R and d.
  Eigen::Index SOffset() const {
    return compact() ? 0 : 1 + general_dim_ * general_dim_ + general_dim_;
  }
  double* SData() { return Doubles() + SOffset(); }
  const double* SData() const { return Doubles() + SOffset(); }
  double* MarginalH() { return SData() + frontal_dim() * separator_dim(); }
  const double* MarginalH() const {
    return SData() + frontal_dim() * separator_dim();
  }
  // Where the slots start: after the doubles (read on every visit of the
  // wildfire, so the compact layout's offset is computed without a branch
  // on the general one's sizes).
  std::size_t SeparatorOffset() const {
    if (compact()) {
      const auto m = 3 * static_cast<Eigen::Index>(separator_size_);
      return sizeof(double) * static_cast<std::size_t>(4 * m + Packed(m));
    }
    return DoublesBytes(general_dim_,
                        static_cast<Eigen::Index>(Header() & kHeaderDimMask));
  }
  std::uint32_t* SeparatorData() {
    return reinterpret_cast<std::uint32_t*>(block_.get() + SeparatorOffset());
  }
  const std::uint32_t* SeparatorData() const {
    return reinterpret_cast<const std::uint32_t*>(block_.get() +
                                                  SeparatorOffset());
  }

  Vector3 d_ = Vector3::Zero();  // the compact layout's d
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

  // The queries below read and write tangent vectors over every slot of
  // `layout` (the variables the tree was eliminated over), slot s's
  // entries at layout.offset(s).
  //
  // Full back-substitution δ = R⁻¹ d from the roots down.
  void BackSubstitute(const Values& layout, std::vector<double>* delta) const;
  // The covariance (dim × dim) of the tangent vector of variable `slot`
  // under the Gaussian with information RᵀR: Σ = Yᵀ Y with Y = R⁻ᵀ E_slot,
  // one forward-substitution along the path from the clique to its root,
  // O(depth · separator size).
  Eigen::MatrixXd MarginalCovariance(const Values& layout,
                                     std::uint32_t slot) const;
  // Every slot's marginal covariance (zero for slots out of the tree) in one
  // top-down pass, O(Σ separator³) in all: for many variables at once.
  std::vector<Eigen::MatrixXd> MarginalCovariances(const Values& layout) const;
  // z = R⁻¹ ε with ε ~ N(0, I): a draw from N(0, (RᵀR)⁻¹).
  void SampleZeroMean(Rng& rng, const Values& layout,
                      std::vector<double>* z) const;
  // Solves RᵀR x = b in place: the adjoint solve.
  void SolveInformation(const Values& layout, std::vector<double>* b) const;

  // Heap bytes held by the cliques (capacities).
  std::size_t MemoryBytes() const;

  // Cliques in an order where every parent precedes its children.
  std::vector<std::uint32_t> TopDownOrder() const;

 private:
  // MarginalCovariances' steps: the row of `slot` in the joint covariance
  // over (parent, parent's separator); clique v's Σ_ss read from its
  // parent's joint J_p; clique v's joint over (frontal, separator), D its
  // frontal dimension (J_p null for a root).
  Eigen::Index JointRow(const Values& layout, std::uint32_t parent,
                        std::uint32_t slot) const;
  Eigen::MatrixXd SeparatorCovariance(const Values& layout, std::uint32_t v,
                                      const Eigen::MatrixXd& J_p) const;
  template <int D>
  void JointCovariance(const Values& layout, std::uint32_t v,
                       const Eigen::MatrixXd* J_p, Eigen::MatrixXd* J) const;

  std::vector<Clique> cliques_;
  std::vector<std::uint32_t> roots_;
};

}  // namespace sigmad
