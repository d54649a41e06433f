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
      d(other.d),
      r_(other.r_) {
  const std::size_t n = BlockBytes(separator_size_);
  if (n > 0) {
    block_ = std::make_unique_for_overwrite<std::byte[]>(n);
    std::copy_n(other.block_.get(), n, block_.get());
  }
}

Clique& Clique::operator=(const Clique& other) {
  if (this != &other) *this = Clique(other);
  return *this;
}

void Clique::SetSeparator(std::span<const std::uint32_t> slots) {
  if (slots.size() > kMaxSeparator) {
    throw Error(ErrorCode::kInternal,
                "a clique's separator of " + std::to_string(slots.size()) +
                    " poses is past the smoother's limit of " +
                    std::to_string(kMaxSeparator));
  }
  if (slots.size() != separator_size_) {
    const std::size_t n = BlockBytes(slots.size());
    block_ = n > 0 ? std::make_unique_for_overwrite<std::byte[]>(n) : nullptr;
    separator_size_ = static_cast<std::uint16_t>(slots.size());
  }
  std::copy(slots.begin(), slots.end(), SeparatorData());
}

Vector3 Clique::Solve(const std::vector<Vector3>& delta) const {
  Vector3 rhs = d;
  const std::span<const std::uint32_t> sep = separator();
  const auto s = S();
  for (std::size_t k = 0; k < sep.size(); ++k) {
    rhs.noalias() -= s.middleCols<3>(3 * k) * delta[sep[k]];
  }
  return R().triangularView<Eigen::Upper>().solve(rhs);
}

void BayesTree::Clear() {
  for (Clique& c : cliques_) {
    c.Unlink();
    c.next_sibling = Clique::kNone;
    c.SetSeparator({});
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

void BayesTree::BackSubstitute(std::vector<Vector3>* delta) const {
  for (std::uint32_t slot : TopDownOrder()) {
    (*delta)[slot] = cliques_[slot].Solve(*delta);
  }
}

Matrix3 BayesTree::MarginalCovariance(std::uint32_t slot) const {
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

  std::vector<Matrix3> rhs(path.size(), Matrix3::Zero());
  rhs[0].setIdentity();
  Matrix3 sigma = Matrix3::Zero();
  for (std::size_t i = 0; i < path.size(); ++i) {
    const Clique& c = cliques_[path[i]];
    const Matrix3 y =
        c.R().transpose().triangularView<Eigen::Lower>().solve(rhs[i]);
    sigma.noalias() += y.transpose() * y;
    const std::span<const std::uint32_t> sep = c.separator();
    for (std::size_t k = 0; k < sep.size(); ++k) {
      const auto up = position.find(sep[k]);
      if (up == position.end()) continue;  // not an ancestor: no coupling
      rhs[up->second].noalias() -= c.S().middleCols<3>(3 * k).transpose() * y;
    }
  }
  return sigma;
}

std::vector<Matrix3> BayesTree::MarginalCovariances() const {
  // Top-down covariance recovery (Kaess & Dellaert, "Covariance recovery
  // from a square root information matrix", 2009, in Bayes-tree form). The
  // conditional R δf + S δs = d with unit-covariance noise gives
  //   Σ_fs = −G Σ_ss,   Σ_ff = R⁻¹R⁻ᵀ + G Σ_ss Gᵀ,   G = R⁻¹ S.
  // In the elimination tree a separator lies within the parent's frontal
  // and separator, so Σ_ss is read from the parent's joint covariance over
  // (parent, its separator). Depth first, a joint is dropped once its
  // children used it.
  std::vector<Matrix3> out(cliques_.size(), Matrix3::Zero());
  std::vector<Eigen::MatrixXd> joint(cliques_.size());
  std::vector<std::size_t> pending(cliques_.size(), 0);
  // The position of `slot` in (parent, parent's separator).
  const auto position_in = [this](std::uint32_t parent, std::uint32_t slot) {
    if (slot == parent) return Eigen::Index{0};
    const std::span<const std::uint32_t> sep = cliques_[parent].separator();
    const auto it = std::find(sep.begin(), sep.end(), slot);
    if (it == sep.end()) {
      throw Error(ErrorCode::kInternal,
                  "marginal covariances: a separator outside its parent's "
                  "clique (not an elimination tree)");
    }
    return static_cast<Eigen::Index>(it - sep.begin()) + 1;
  };
  std::vector<Eigen::Index> at;  // the separator's positions in the parent
  std::vector<std::uint32_t> stack(roots_.rbegin(), roots_.rend());
  while (!stack.empty()) {
    const std::uint32_t v = stack.back();
    stack.pop_back();
    const Clique& c = cliques_[v];
    const Eigen::Index m = static_cast<Eigen::Index>(c.separator().size());
    const Matrix3 R_inv =
        c.R().triangularView<Eigen::Upper>().solve(Matrix3::Identity().eval());
    Eigen::MatrixXd& J = joint[v];
    J.setZero(3 * (m + 1), 3 * (m + 1));
    J.topLeftCorner<3, 3>() = R_inv * R_inv.transpose();
    if (m > 0) {
      const std::uint32_t p = static_cast<std::uint32_t>(c.parent);
      const Eigen::MatrixXd& J_p = joint[p];
      at.clear();
      for (std::uint32_t slot : c.separator()) {
        at.push_back(position_in(p, slot));
      }
      Eigen::MatrixXd sigma_ss(3 * m, 3 * m);
      for (Eigen::Index a = 0; a < m; ++a) {
        for (Eigen::Index b = 0; b < m; ++b) {
          sigma_ss.block<3, 3>(3 * a, 3 * b) =
              J_p.block<3, 3>(3 * at[a], 3 * at[b]);
        }
      }
      const Eigen::MatrixXd G = R_inv * c.S();  // 3 x 3m
      const Eigen::MatrixXd sigma_fs = -G * sigma_ss;
      J.topLeftCorner<3, 3>().noalias() -= sigma_fs * G.transpose();
      J.topRightCorner(3, 3 * m) = sigma_fs;
      J.bottomLeftCorner(3 * m, 3) = sigma_fs.transpose();
      J.bottomRightCorner(3 * m, 3 * m) = sigma_ss;
      if (--pending[p] == 0) joint[p] = Eigen::MatrixXd();
    }
    // Exactly symmetric (the products above round each side differently).
    const Matrix3 sigma_ff = J.topLeftCorner<3, 3>();
    J.topLeftCorner<3, 3>() = 0.5 * (sigma_ff + sigma_ff.transpose());
    out[v] = J.topLeftCorner<3, 3>();
    ForEachChild(v, [&](std::uint32_t child) {
      ++pending[v];
      stack.push_back(child);
    });
    if (pending[v] == 0) J = Eigen::MatrixXd();
  }
  return out;
}

void BayesTree::SampleZeroMean(Rng& rng, std::vector<Vector3>* z) const {
  z->assign(cliques_.size(), Vector3::Zero());
  for (std::uint32_t slot : TopDownOrder()) {
    const Clique& c = cliques_[slot];
    Vector3 rhs(rng.Normal(), rng.Normal(), rng.Normal());
    const std::span<const std::uint32_t> sep = c.separator();
    for (std::size_t k = 0; k < sep.size(); ++k) {
      rhs.noalias() -= c.S().middleCols<3>(3 * k) * (*z)[sep[k]];
    }
    (*z)[slot] = c.R().triangularView<Eigen::Upper>().solve(rhs);
  }
}

void BayesTree::SolveInformation(std::vector<Vector3>* b) const {
  // RᵀR x = b: Rᵀ y = b bottom-up (children before parents), then R x = y
  // top-down. Row block of Rᵀ for a: Rₐᵀ yₐ + Σ_{c: a ∈ sep(c)} S_c[a]ᵀ y_c.
  const std::vector<std::uint32_t> order = TopDownOrder();
  std::vector<Vector3>& v = *b;
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    const Clique& c = cliques_[*it];
    v[*it] = c.R().transpose().triangularView<Eigen::Lower>().solve(v[*it]);
    const std::span<const std::uint32_t> sep = c.separator();
    for (std::size_t k = 0; k < sep.size(); ++k) {
      v[sep[k]].noalias() -= c.S().middleCols<3>(3 * k).transpose() * v[*it];
    }
  }
  for (std::uint32_t slot : order) {
    const Clique& c = cliques_[slot];
    Vector3 rhs = v[slot];
    const std::span<const std::uint32_t> sep = c.separator();
    for (std::size_t k = 0; k < sep.size(); ++k) {
      rhs.noalias() -= c.S().middleCols<3>(3 * k) * v[sep[k]];
    }
    v[slot] = c.R().triangularView<Eigen::Upper>().solve(rhs);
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
