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
  for (std::uint32_t s : state.order) EliminateOne(s);
}

void Isam2::AddCachedMarginal(std::uint32_t child) {
  const Clique& c = tree_.clique(child);
  const std::span<const std::uint32_t> sep = c.separator();
  const auto marginal_r = c.marginal_r();
  for (std::size_t j = 0; j < sep.size(); ++j) {
    const int pj = front_pos_[sep[j]];
    front_r_.segment<3>(pj) += marginal_r.segment<3>(3 * j);
    for (std::size_t i = 0; i < sep.size(); ++i) {
      const int pi = front_pos_[sep[i]];
      for (int b = 0; b < 3; ++b) {
        for (int a = 0; a < 3; ++a) {
          front_H_(pi + a, pj + b) +=
              c.marginal_H(static_cast<Eigen::Index>(3 * i) + a,
                           static_cast<Eigen::Index>(3 * j) + b);
        }
      }
    }
  }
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
  for (std::size_t k = 0; k < sep.size(); ++k) {
    front_pos_[sep[k]] = static_cast<std::int32_t>(3 * (k + 1));
  }
}

void Isam2::EliminateOne(std::uint32_t v) {
  Clique& clique = tree_.clique(v);
  const std::vector<std::uint32_t>& sep = separator_;
  const auto pos = static_cast<std::uint32_t>(elim_pos_[v]);
  CollectFrontKeys(v, pos);

  // Assemble the dense information matrix and vector of the front.
  const Eigen::Index dim = static_cast<Eigen::Index>(3 * (sep.size() + 1));
  if (front_H_.rows() < dim) {
    front_H_.resize(2 * dim, 2 * dim);
    front_r_.resize(2 * dim);
  }
  auto H = front_H_.topLeftCorner(dim, dim);
  auto r = front_r_.head(dim);
  H.setZero();
  r.setZero();
  pending_.ForEach(pos, [&](std::int32_t item) {
    if (item >= 0) {
      AddLinearizedFactor(static_cast<std::uint32_t>(item));
    } else {
      AddCachedMarginal(static_cast<std::uint32_t>(-item - 1));
    }
  });

  // Eliminate v: H_ff = LLᵀ, R = Lᵀ, S = L⁻¹ H_fs, d = L⁻¹ r_f; the marginal
  // on the separator is H_ss − SᵀS, r_s − Sᵀd (Schur complement).
  const Matrix3 H_ff = H.topLeftCorner<3, 3>();
  const Eigen::LLT<Matrix3> llt(H_ff);
  const double scale = std::max(H_ff.diagonal().maxCoeff(), 1e-300);
  const Matrix3 L = llt.matrixL();
  if (llt.info() != Eigen::Success ||
      L.diagonal().cwiseAbs2().minCoeff() <= 1e-13 * scale) {
    for (std::uint32_t s : sep) front_pos_[s] = -1;
    front_pos_[v] = -1;
    const Key key = theta_.keys()[v];
    throw IndeterminateSystemError(
        key, "the system is indeterminate at pose " + std::to_string(key) +
                 ": its factors do not constrain all of x, y and heading "
                 "(add a prior, a full-pose gps or odometry to a "
                 "constrained pose)");
  }
  const Eigen::Index m = dim - 3;
  clique.SetR(L.transpose());
  clique.d = L.triangularView<Eigen::Lower>().solve(r.head<3>());
  clique.SetSeparator(sep);
  if (m > 0) {  // a root has no separator and passes nothing on
    auto S = clique.S();
    auto marginal_r = clique.marginal_r();
    S = L.triangularView<Eigen::Lower>().solve(H.topRightCorner(3, m));
    clique.SetMarginalH(H.bottomRightCorner(m, m));
    marginal_r.noalias() = r.tail(m);
    marginal_r.noalias() -= S.transpose() * clique.d;
  }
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
