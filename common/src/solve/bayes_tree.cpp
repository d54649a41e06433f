#include "sigmad/solve/bayes_tree.h"

#include <algorithm>
#include <unordered_map>

#include "sigmad/data/random.h"
#include "sigmad/error.h"
#include "sigmad/util/memory_bytes.h"

namespace sigmad {

Clique::Clique(const Clique& other)
    : parent(other.parent),
      first_child(other.first_child),
      next_sibling(other.next_sibling),
      separator_size_(other.separator_size_),
      in_tree(other.in_tree),
      general_dim_(other.general_dim_),
      d_(other.d_),
      r_(other.r_) {
  const std::size_t n = other.HeapBytes();
  if (n > 0) {
    block_ = std::make_unique_for_overwrite<std::byte[]>(n);
    std::copy_n(other.block_.get(), n, block_.get());
  }
}

Clique& Clique::operator=(const Clique& other) {
  if (this != &other) *this = Clique(other);
  return *this;
}

void Clique::SetSeparator(std::span<const std::uint32_t> slots,
                          const Values& layout, int frontal_dim) {
  if (slots.size() > kMaxSeparator) {
    throw Error(ErrorCode::kInternal,
                "a clique's separator of " + std::to_string(slots.size()) +
                    " variables is past the smoother's limit of " +
                    std::to_string(kMaxSeparator));
  }
  Eigen::Index m = 3 * static_cast<Eigen::Index>(slots.size());
  bool all_three = frontal_dim == 3;
  if (!layout.all_poses()) {
    m = 0;
    for (std::uint32_t s : slots) {
      const int w = layout.dim(s);
      m += w;
      all_three = all_three && w == 3;
    }
  }
  const int general = all_three ? 0 : frontal_dim;
  if (general != 0) {
    SetGeneralSizes(general, m, slots.size());
  } else if (general != general_dim_ || slots.size() != separator_size_ ||
             m != separator_dim()) {
    const std::size_t n = BlockBytes(general, m, slots.size());
    block_ = n > 0 ? std::make_unique_for_overwrite<std::byte[]>(n) : nullptr;
    general_dim_ = 0;
    separator_size_ = static_cast<std::uint16_t>(slots.size());
  }
  std::copy(slots.begin(), slots.end(), SeparatorData());
}

void Clique::SetGeneralSizes(int general, Eigen::Index m, std::size_t k) {
  // Words of 8 bytes; a new block has a quarter to spare, an old one is
  // kept while it is large enough and not four times too large.
  const std::size_t need = (BlockBytes(general, m, k) + 7) / 8;
  const std::size_t have =
      general == general_dim_ && block_ ? HeapBytes() / 8 : 0;
  std::size_t words = have;
  if (need > have || 4 * need < have) {
    words = need + need / 4;
    if (words > kHeaderDimMask) {
      throw Error(ErrorCode::kInternal, "a clique's block of " +
                                            std::to_string(8 * words) +
                                            " bytes is past the limit");
    }
    block_ = std::make_unique_for_overwrite<std::byte[]>(8 * words);
  }
  general_dim_ = static_cast<std::uint8_t>(general);
  separator_size_ = static_cast<std::uint16_t>(k);
  *reinterpret_cast<std::uint64_t*>(block_.get()) =
      static_cast<std::uint64_t>(m) | (static_cast<std::uint64_t>(words) << 32);
}

void Clique::SetMarginalHFromUpper(const double* upper, Eigen::Index stride) {
  double* h = MarginalH();
  for (Eigen::Index j = 0; j < separator_dim(); ++j) {
    std::copy_n(upper + j * stride, j + 1, h + Packed(j));
  }
}

void Clique::ClearConditional() {
  block_.reset();
  separator_size_ = 0;
  general_dim_ = 0;
  d_.setZero();
  r_ = {1.0, 0.0, 1.0, 0.0, 0.0, 1.0};
}

void BayesTree::Clear() {
  for (Clique& c : cliques_) {
    c.Unlink();
    c.next_sibling = Clique::kNone;
    c.ClearConditional();
  }
  roots_.clear();
}

std::vector<std::uint32_t> BayesTree::TopDownOrder() const {
  std::vector<std::uint32_t> order(roots_.begin(), roots_.end());
  order.reserve(cliques_.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    ForEachChild(order[i], [&](std::uint32_t c) { order.push_back(c); });
  }
  return order;
}

void BayesTree::BackSubstitute(const Values& layout,
                               std::vector<double>* delta) const {
  for (std::uint32_t slot : TopDownOrder()) {
    const Clique& c = cliques_[slot];
    c.WithFrontalDim([&](auto frontal) {
      constexpr int D = decltype(frontal)::value;
      Eigen::Map<Clique::DVector<D>>(delta->data() + layout.offset(slot)) =
          c.Solve<D>(layout, delta->data());
    });
  }
}

Eigen::MatrixXd BayesTree::MarginalCovariance(const Values& layout,
                                              std::uint32_t slot) const {
  // Forward substitution Rᵀ Y = E_slot: Y is zero but on the path from the
  // clique to its root, and Σ = Yᵀ Y. For a path clique a,
  // Rₐᵀ Yₐ = E_slot[a] − Σ S_c[a]ᵀ Y_c over the path cliques c below a whose
  // separator holds a. Separators hold ancestors only, so walking up the
  // path and scattering each Y_c into its separator's right-hand sides
  // finishes every rhs before its clique is reached: O(path · separator).
  std::vector<std::uint32_t> path;
  for (std::int32_t c = static_cast<std::int32_t>(slot); c != Clique::kNone;
       c = cliques_[c].parent) {
    path.push_back(static_cast<std::uint32_t>(c));
  }
  std::unordered_map<std::uint32_t, std::size_t> position;
  position.reserve(path.size());
  for (std::size_t i = 0; i < path.size(); ++i) position.emplace(path[i], i);

  return WithBlockDim(layout.dim(slot), [&](auto target) -> Eigen::MatrixXd {
    constexpr int T = decltype(target)::value;
    // The rhs of path clique i: dim(path[i]) x T, by column, at at[i].
    std::vector<std::size_t> at(path.size() + 1, 0);
    for (std::size_t i = 0; i < path.size(); ++i) {
      at[i + 1] = at[i] + static_cast<std::size_t>(layout.dim(path[i])) * T;
    }
    std::vector<double> rhs(at.back(), 0.0);
    Eigen::Map<Eigen::Matrix<double, T, T>>(rhs.data()).setIdentity();
    Eigen::Matrix<double, T, T> sigma = Eigen::Matrix<double, T, T>::Zero();
    for (std::size_t i = 0; i < path.size(); ++i) {
      const Clique& c = cliques_[path[i]];
      c.WithFrontalDim([&](auto frontal) {
        constexpr int D = decltype(frontal)::value;
        const Eigen::Matrix<double, D, T> y =
            c.R<D>().transpose().template triangularView<Eigen::Lower>().solve(
                Eigen::Map<const Eigen::Matrix<double, D, T>>(rhs.data() +
                                                              at[i]));
        sigma.noalias() += y.transpose() * y;
        const auto s = c.S<D>();
        const std::span<const std::uint32_t> sep = c.separator();
        c.ForEachSeparatorBlock(layout, [&](std::size_t k, Eigen::Index col,
                                            auto width) {
          constexpr int W = decltype(width)::value;
          const auto up = position.find(sep[k]);
          if (up == position.end()) return;  // not an ancestor: no coupling
          Eigen::Map<Eigen::Matrix<double, W, T>>(rhs.data() + at[up->second])
              .noalias() -= s.template middleCols<W>(col).transpose() * y;
        });
      });
    }
    return sigma;
  });
}

Eigen::Index BayesTree::JointRow(const Values& layout, std::uint32_t parent,
                                 std::uint32_t slot) const {
  if (slot == parent) return 0;
  const Clique& p = cliques_[parent];
  Eigen::Index found = -1;
  const std::span<const std::uint32_t> sep = p.separator();
  p.ForEachSeparatorBlock(layout, [&](std::size_t k, Eigen::Index col, auto) {
    if (sep[k] == slot) found = p.frontal_dim() + col;
  });
  if (found < 0) {
    throw Error(ErrorCode::kInternal,
                "marginal covariances: a separator outside its parent's "
                "clique (not an elimination tree)");
  }
  return found;
}

Eigen::MatrixXd BayesTree::SeparatorCovariance(
    const Values& layout, std::uint32_t v, const Eigen::MatrixXd& J_p) const {
  const Clique& c = cliques_[v];
  const auto p = static_cast<std::uint32_t>(c.parent);
  struct Block {
    Eigen::Index column, width, at;  // in S, and the row in J_p
  };
  std::vector<Block> blocks;
  const std::span<const std::uint32_t> sep = c.separator();
  c.ForEachSeparatorBlock(
      layout, [&](std::size_t k, Eigen::Index col, auto width) {
        blocks.push_back(
            {col, decltype(width)::value, JointRow(layout, p, sep[k])});
      });
  Eigen::MatrixXd sigma_ss(c.separator_dim(), c.separator_dim());
  for (const Block& a : blocks) {
    for (const Block& b : blocks) {
      sigma_ss.block(a.column, b.column, a.width, b.width) =
          J_p.block(a.at, b.at, a.width, b.width);
    }
  }
  return sigma_ss;
}

template <int D>
void BayesTree::JointCovariance(const Values& layout, std::uint32_t v,
                                const Eigen::MatrixXd* J_p,
                                Eigen::MatrixXd* J) const {
  // Σ_fs = −G Σ_ss, Σ_ff = R⁻¹R⁻ᵀ + G Σ_ss Gᵀ, G = R⁻¹ S.
  const Clique& c = cliques_[v];
  const Eigen::Index m = c.separator_dim();
  const Clique::RMatrix<D> R_inv =
      c.R<D>().template triangularView<Eigen::Upper>().solve(
          Clique::RMatrix<D>::Identity().eval());
  J->setZero(D + m, D + m);
  J->template topLeftCorner<D, D>() = R_inv * R_inv.transpose();
  if (m > 0) {
    const Eigen::MatrixXd sigma_ss = SeparatorCovariance(layout, v, *J_p);
    const Eigen::MatrixXd G = R_inv * c.S<D>();  // D x m
    const Eigen::MatrixXd sigma_fs = -G * sigma_ss;
    J->template topLeftCorner<D, D>().noalias() -= sigma_fs * G.transpose();
    J->topRightCorner(D, m) = sigma_fs;
    J->bottomLeftCorner(m, D) = sigma_fs.transpose();
    J->bottomRightCorner(m, m) = sigma_ss;
  }
  // Exactly symmetric (the products above round each side differently).
  const Clique::RMatrix<D> sigma_ff = J->template topLeftCorner<D, D>();
  J->template topLeftCorner<D, D>() = 0.5 * (sigma_ff + sigma_ff.transpose());
}

std::vector<Eigen::MatrixXd> BayesTree::MarginalCovariances(
    const Values& layout) const {
  // Top-down covariance recovery (Kaess & Dellaert, "Covariance recovery
  // from a square root information matrix", 2009, in Bayes-tree form): the
  // conditional R δf + S δs = d with unit-covariance noise gives each
  // clique's joint covariance over (frontal, separator) from Σ_ss
  // (JointCovariance). In the elimination tree a separator lies within the
  // parent's frontal and separator, so Σ_ss is read from the parent's
  // joint. Depth first, a joint is dropped once its children used it.
  const std::size_t n = layout.size();
  std::vector<Eigen::MatrixXd> out(n);
  for (std::size_t s = 0; s < n; ++s) {
    out[s].setZero(layout.dim(s), layout.dim(s));
  }
  std::vector<Eigen::MatrixXd> joint(n);
  std::vector<std::size_t> pending(n, 0);
  std::vector<std::uint32_t> stack(roots_.rbegin(), roots_.rend());
  while (!stack.empty()) {
    const std::uint32_t v = stack.back();
    stack.pop_back();
    const Clique& c = cliques_[v];
    const bool root = c.separator().empty();
    const auto p = static_cast<std::uint32_t>(root ? v : c.parent);
    c.WithFrontalDim([&](auto frontal) {
      constexpr int D = decltype(frontal)::value;
      JointCovariance<D>(layout, v, root ? nullptr : &joint[p], &joint[v]);
      out[v] = joint[v].template topLeftCorner<D, D>();
    });
    if (!root && --pending[p] == 0) joint[p] = Eigen::MatrixXd();
    ForEachChild(v, [&](std::uint32_t child) {
      ++pending[v];
      stack.push_back(child);
    });
    if (pending[v] == 0) joint[v] = Eigen::MatrixXd();
  }
  return out;
}

void BayesTree::SampleZeroMean(Rng& rng, const Values& layout,
                               std::vector<double>* z) const {
  z->assign(layout.TangentDim(), 0.0);
  for (std::uint32_t slot : TopDownOrder()) {
    const Clique& c = cliques_[slot];
    c.WithFrontalDim([&](auto frontal) {
      constexpr int D = decltype(frontal)::value;
      Clique::DVector<D> rhs;
      if constexpr (D == 3) {
        rhs = Vector3(rng.Normal(), rng.Normal(), rng.Normal());
      } else {
        for (int i = 0; i < D; ++i) rhs[i] = rng.Normal();
      }
      Eigen::Map<Clique::DVector<D>>(z->data() + layout.offset(slot)) =
          c.SolveFor<D>(layout, rhs, z->data());
    });
  }
}

void BayesTree::SolveInformation(const Values& layout,
                                 std::vector<double>* b) const {
  // RᵀR x = b: Rᵀ y = b bottom-up (children before parents), then R x = y
  // top-down. Row block of Rᵀ for a: Rₐᵀ yₐ + Σ_{c: a ∈ sep(c)} S_c[a]ᵀ y_c.
  const std::vector<std::uint32_t> order = TopDownOrder();
  double* v = b->data();
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    const Clique& c = cliques_[*it];
    c.WithFrontalDim([&](auto frontal) {
      constexpr int D = decltype(frontal)::value;
      Eigen::Map<Clique::DVector<D>> y(v + layout.offset(*it));
      y = c.R<D>().transpose().template triangularView<Eigen::Lower>().solve(y);
      const auto s = c.S<D>();
      const std::span<const std::uint32_t> sep = c.separator();
      c.ForEachSeparatorBlock(layout, [&](std::size_t k, Eigen::Index col,
                                          auto width) {
        constexpr int W = decltype(width)::value;
        Eigen::Map<Clique::DVector<W>>(v + layout.offset(sep[k])).noalias() -=
            s.template middleCols<W>(col).transpose() * y;
      });
    });
  }
  for (std::uint32_t slot : order) {
    const Clique& c = cliques_[slot];
    c.WithFrontalDim([&](auto frontal) {
      constexpr int D = decltype(frontal)::value;
      Eigen::Map<Clique::DVector<D>> x(v + layout.offset(slot));
      x = c.SolveFor<D>(layout, x, v);
    });
  }
}

std::size_t BayesTree::MemoryBytes() const {
  std::size_t bytes = HeapBytes(cliques_) + HeapBytes(roots_);
  for (const Clique& c : cliques_) {
    bytes += c.HeapBytes();
  }
  return bytes;
}

}  // namespace sigmad
