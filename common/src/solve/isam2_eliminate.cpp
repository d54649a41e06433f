// iSAM2 re-elimination of the removed top (Alg. 2, lines 3-5): constrained
// ordering, then multifrontal Cholesky, one dense front per pose.
#include <Eigen/Cholesky>
#include <algorithm>

#include "sigmad/error.h"
#include "sigmad/solve/isam2.h"

namespace sigmad {

void Isam2::OrderRemoved(UpdateState& state) {
  const int n = static_cast<int>(state.removed.size());
  // Groups: 0 the rest, 1 old poses of new factors, 2 new poses, so that the
  // newest poses end up at the root (Kaess et al. 2012, §5.2).
  state.group.assign(n, 0);
  for (int i = 0; i < n; ++i) elim_pos_[state.removed[i]] = i;  // local index
  int group_size[3] = {0, 0, 0};
  for (int i = 0; i < n; ++i) {
    if (state.removed[i] >= state.old_num_slots) state.group[i] = 2;
  }
  for (std::uint32_t f : state.new_factors) {
    for (int k = 0; k < factors_[f].arity(); ++k) {
      const std::uint32_t s = factor_slots_[f][k];
      if (s < state.old_num_slots) state.group[elim_pos_[s]] = 1;
    }
  }
  for (int i = 0; i < n; ++i) ++group_size[state.group[i]];

  state.order.resize(n);
  if (group_size[0] <= 1 && group_size[1] <= 1 && group_size[2] <= 1) {
    // Nothing to choose: one pose per group at most.
    int p = 0;
    for (int g = 0; g < 3; ++g) {
      for (int i = 0; i < n; ++i) {
        if (state.group[i] == g) state.order[p++] = state.removed[i];
      }
    }
  } else {
    state.row_ptr.assign(1, 0);
    state.row_vars.clear();
    for (std::uint32_t f : state.gathered) {
      state.row_vars.push_back(elim_pos_[factor_slots_[f][0]]);
      if (factors_[f].arity() == 2) {
        state.row_vars.push_back(elim_pos_[factor_slots_[f][1]]);
      }
      state.row_ptr.push_back(static_cast<std::int32_t>(state.row_vars.size()));
    }
    for (std::uint32_t o : state.orphans) {
      for (std::uint32_t s : tree_.clique(o).separator()) {
        state.row_vars.push_back(elim_pos_[s]);
      }
      state.row_ptr.push_back(static_cast<std::int32_t>(state.row_vars.size()));
    }
    ordering_.Compute(n, state.row_ptr, state.row_vars, state.group,
                      &state.permutation);
    for (int p = 0; p < n; ++p) {
      state.order[p] = state.removed[state.permutation[p]];
    }
  }
  for (int p = 0; p < n; ++p) elim_pos_[state.order[p]] = p;
}

void Isam2::EliminateRemoved(UpdateState& state) {
  // Lists by elimination position.
  pending_.Assign(state.order.size());
  // Each input factor goes to the front of its key eliminated first; an
  // orphan's marginal is encoded as −(orphan + 1).
  for (std::uint32_t f : state.gathered) {
    const auto& slots = factor_slots_[f];
    const std::uint32_t first =
        elim_pos_[slots[0]] <= elim_pos_[slots[1]] ? slots[0] : slots[1];
    pending_.PushBack(static_cast<std::uint32_t>(elim_pos_[first]),
                      static_cast<std::int32_t>(f));
  }
  for (std::uint32_t o : state.orphans) {
    const std::span<const std::uint32_t> sep = tree_.clique(o).separator();
    std::uint32_t first = sep.front();
    for (std::uint32_t s : sep) {
      if (elim_pos_[s] < elim_pos_[first]) first = s;
    }
    pending_.PushBack(static_cast<std::uint32_t>(elim_pos_[first]),
                      -static_cast<std::int32_t>(o) - 1);
  }
  chain_ = Clique::kNone;
  for (std::uint32_t s : state.order) EliminateOne(s);
}

void Isam2::AddCachedMarginal(std::uint32_t child) {
  // The child's marginal on its separator into the front at the rows and
  // columns of separator variables i and j: the upper triangle, read column
  // by column, and the whole of each diagonal block (the fronts' kernels
  // read nothing else). An orphan's separator, kept in its old order, can
  // put a block above the diagonal below it in the front: its transpose is
  // added there.
  const Clique& c = tree_.clique(child);
  const std::span<const std::uint32_t> sep = c.separator();
  const auto marginal_r = c.marginal_r();
  c.ForEachSeparatorBlock(
      theta_, [&](std::size_t j, Eigen::Index cj, auto width_j) {
        constexpr int Wj = decltype(width_j)::value;
        const int pj = front_pos_[sep[j]];
        front_r_.segment<Wj>(pj) += marginal_r.segment<Wj>(cj);
        for (int b = 0; b < Wj; ++b) {
          const double* column = c.marginal_H_column(cj + b) + cj;
          for (int a = 0; a < b; ++a) {
            front_H_(pj + a, pj + b) += column[a];
            front_H_(pj + b, pj + a) += column[a];
          }
          front_H_(pj + b, pj + b) += column[b];
        }
        c.ForEachSeparatorBlock(
            theta_, [&](std::size_t i, Eigen::Index ci, auto width_i) {
              if (i >= j) return;
              constexpr int Wi = decltype(width_i)::value;
              const int pi = front_pos_[sep[i]];
              for (int b = 0; b < Wj; ++b) {
                const Eigen::Map<const Eigen::Matrix<double, Wi, 1>> block(
                    c.marginal_H_column(cj + b) + ci);
                if (pi < pj) {
                  front_H_.block<Wi, 1>(pi, pj + b) += block;
                } else {
                  front_H_.block<1, Wi>(pj + b, pi) += block.transpose();
                }
              }
            });
      });
}

bool Isam2::ContinuesChain(std::uint32_t v) const {
  if (chain_ == Clique::kNone || theta_.dim(v) != 6) return false;
  const Clique& last = tree_.clique(static_cast<std::uint32_t>(chain_));
  if (last.parent != static_cast<std::int32_t>(v)) return false;
  const std::span<const std::uint32_t> sep = last.separator();
  return sep.size() == separator_.size() + 1 &&
         std::equal(separator_.begin(), separator_.end(), sep.begin() + 1);
}

void Isam2::CollectFrontKeys(std::uint32_t v, std::uint32_t pos) {
  std::vector<std::uint32_t>& sep = separator_;
  sep.clear();
  front_pos_[v] = 0;
  auto add_key = [&](std::uint32_t s) {
    if (front_pos_[s] < 0) {
      front_pos_[s] = 0;
      sep.push_back(s);
    }
  };
  pending_.ForEach(pos, [&](std::int32_t item) {
    if (item >= 0) {
      add_key(factor_slots_[item][0]);
      add_key(factor_slots_[item][1]);
    } else {
      for (std::uint32_t s : tree_.clique(-item - 1).separator()) add_key(s);
    }
  });
  std::sort(sep.begin(), sep.end(), [&](std::uint32_t a, std::uint32_t b) {
    return elim_pos_[a] < elim_pos_[b];
  });
  // Rows and columns in the front: the frontal variable's, then each
  // separator variable's in turn.
  const bool poses = theta_.all_poses();
  int row = poses ? 3 : theta_.dim(v);
  for (std::uint32_t s : sep) {
    front_pos_[s] = row;
    row += poses ? 3 : theta_.dim(s);
  }
  front_dim_ = row;
}

void Isam2::EliminateOne(std::uint32_t v) {
  const auto pos = static_cast<std::uint32_t>(elim_pos_[v]);
  CollectFrontKeys(v, pos);

  // Assemble the dense information matrix and vector of the front: from
  // zero, or on the Schur complement the last clique, v's child, left in
  // place when its separator is v's front (a chain of SE(3) poses: that
  // child's marginal is there already).
  const Eigen::Index dim = front_dim_;
  std::int32_t skipped = 0;  // no item is 0 (−(clique + 1) < 0 ≤ factor)
  if (ContinuesChain(v)) {
    front_offset_ = chain_offset_;
    front_pos_[v] += front_offset_;
    for (std::uint32_t s : separator_) front_pos_[s] += front_offset_;
    skipped = -chain_ - 1;
  } else {
    front_offset_ = 0;
    if (front_H_.rows() < dim) {
      front_H_.resize(2 * dim, 2 * dim);
      front_r_.resize(2 * dim);
    }
    front_H_.topLeftCorner(dim, dim).setZero();
    front_r_.head(dim).setZero();
  }
  chain_ = Clique::kNone;
  pending_.ForEach(pos, [&](std::int32_t item) {
    if (item >= 0) {
      AddLinearizedFactor(static_cast<std::uint32_t>(item));
    } else if (item != skipped) {
      AddCachedMarginal(static_cast<std::uint32_t>(-item - 1));
    }
  });
  if (theta_.all_poses()) {
    EliminateFront<3>(v);
  } else {
    WithBlockDim(theta_.dim(v), [&](auto frontal) {
      EliminateFront<decltype(frontal)::value>(v);
    });
  }
  LinkClique(v);
}

template <int D>
void Isam2::EliminateFront(std::uint32_t v) {
  if constexpr (D == 6) {
    EliminateFrontInPlace(v);
    return;
  }
  // Eliminate v: H_ff = LLᵀ, R = Lᵀ, S = L⁻¹ H_fs, d = L⁻¹ r_f; the marginal
  // on the separator is H_ss − SᵀS, r_s − Sᵀd (Schur complement).
  Clique& clique = tree_.clique(v);
  const Eigen::Index dim = front_dim_;
  auto H = front_H_.topLeftCorner(dim, dim);
  auto r = front_r_.head(dim);
  using Square = Eigen::Matrix<double, D, D>;
  const Square H_ff = H.template topLeftCorner<D, D>();
  const Eigen::LLT<Square> llt(H_ff);
  const double scale = std::max(H_ff.diagonal().maxCoeff(), 1e-300);
  const Square L = llt.matrixL();
  if (llt.info() != Eigen::Success ||
      L.diagonal().cwiseAbs2().minCoeff() <= 1e-13 * scale) {
    for (std::uint32_t s : separator_) front_pos_[s] = -1;
    front_pos_[v] = -1;
    ThrowIndeterminate(v);
  }
  const Eigen::Index m = dim - D;
  clique.SetSeparator(separator_, theta_, D);
  clique.template SetR<D>(L.transpose());
  clique.template d<D>() =
      L.template triangularView<Eigen::Lower>().solve(r.template head<D>());
  if (m > 0) {  // a root has no separator and passes nothing on
    auto S = clique.template S<D>();
    auto marginal_r = clique.marginal_r();
    S = L.template triangularView<Eigen::Lower>().solve(H.topRightCorner(D, m));
    clique.template SetMarginalH<D>(H.bottomRightCorner(m, m));
    marginal_r.noalias() = r.tail(m);
    marginal_r.noalias() -= S.transpose() * clique.template d<D>();
  }
}

void Isam2::EliminateFrontInPlace(std::uint32_t v) {
  // EliminateFront for an SE(3) pose, reading the front's upper triangle
  // only and leaving the Schur complement H_ss − SᵀS, r_s − Sᵀd in place
  // (a symmetric rank-6 update of its upper triangle), where v's parent
  // may continue (ContinuesChain).
  constexpr int D = 6;
  Clique& clique = tree_.clique(v);
  const Eigen::Index dim = front_dim_;
  auto H = front_H_.block(front_offset_, front_offset_, dim, dim);
  auto r = front_r_.segment(front_offset_, dim);
  using Square = Eigen::Matrix<double, D, D>;
  const Square H_ff =
      H.template topLeftCorner<D, D>().template selfadjointView<Eigen::Upper>();
  const Eigen::LLT<Square> llt(H_ff);
  const double scale = std::max(H_ff.diagonal().maxCoeff(), 1e-300);
  const Square L = llt.matrixL();
  if (llt.info() != Eigen::Success ||
      L.diagonal().cwiseAbs2().minCoeff() <= 1e-13 * scale) {
    for (std::uint32_t s : separator_) front_pos_[s] = -1;
    front_pos_[v] = -1;
    ThrowIndeterminate(v);
  }
  const Eigen::Index m = dim - D;
  clique.SetSeparator(separator_, theta_, D);
  clique.template SetR<D>(L.transpose());
  clique.template d<D>() =
      L.template triangularView<Eigen::Lower>().solve(r.template head<D>());
  if (m == 0) return;  // a root has no separator and passes nothing on
  auto S = clique.template S<D>();
  S = L.template triangularView<Eigen::Lower>().solve(H.topRightCorner(D, m));
  auto H_ss = H.bottomRightCorner(m, m);
  H_ss.template selfadjointView<Eigen::Upper>().rankUpdate(S.transpose(), -1.0);
  clique.SetMarginalHFromUpper(&H_ss(0, 0), H_ss.outerStride());
  auto r_s = r.tail(m);
  r_s.noalias() -= S.transpose() * clique.template d<D>();
  clique.marginal_r() = r_s;
  chain_ = static_cast<std::int32_t>(v);
  chain_offset_ = front_offset_ + D;
}

void Isam2::ThrowIndeterminate(std::uint32_t v) const {
  const Key key = theta_.keys()[v];
  if (theta_.kind(v) == VariableKind::kPose2) {
    throw IndeterminateSystemError(
        key, "the system is indeterminate at pose " + std::to_string(key) +
                 ": its factors do not constrain all of x, y and heading "
                 "(add a prior, a full-pose gps or odometry to a "
                 "constrained pose)");
  }
  throw IndeterminateSystemError(
      key, "the system is indeterminate at variable " + std::to_string(key) +
               " (a " + std::string(KindName(theta_.kind(v))) +
               "): its factors do not constrain every one of its " +
               std::to_string(theta_.dim(v)) + " components");
}

void Isam2::LinkClique(std::uint32_t v) {
  Clique& clique = tree_.clique(v);
  const std::vector<std::uint32_t>& sep = separator_;
  clique.in_tree = true;
  for (std::uint32_t s : sep) front_pos_[s] = -1;
  front_pos_[v] = -1;
  if (sep.empty()) {
    clique.parent = Clique::kNone;
    tree_.mutable_roots().push_back(v);
  } else {
    clique.parent = static_cast<std::int32_t>(sep.front());
    tree_.AddChild(sep.front(), v);
    pending_.PushBack(static_cast<std::uint32_t>(elim_pos_[sep.front()]),
                      -static_cast<std::int32_t>(v) - 1);
  }
}

}  // namespace sigmad
