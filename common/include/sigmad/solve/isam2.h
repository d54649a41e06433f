// The incremental smoother: iSAM2 (Kaess et al., "iSAM2: Incremental
// smoothing and mapping using the Bayes tree", IJRR 2012) over graphs of
// SE(2) poses and the variables of other kinds their factors take (2D
// landmarks: DESIGN.md §3a). Update() is Algorithm 1 with fluid relinearization
// (Alg. 5) and partial back-substitution (Alg. 4); each step is a function of
// its own.
//
// A smoother is a value: it owns its graph, linearization point and Bayes
// tree, touches no global state, and is cheap to Reset() and reuse.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "sigmad/graph/factor.h"
#include "sigmad/graph/factor_graph.h"
#include "sigmad/graph/values.h"
#include "sigmad/linear/constrained_ordering.h"
#include "sigmad/solve/bayes_tree.h"
#include "sigmad/solve/isam2_options.h"
#include "sigmad/solve/list_pool.h"
#include "sigmad/solve/recent_linearizations.h"

namespace sigmad {

class Rng;

struct Isam2UpdateResult {
  int variables_reeliminated = 0;  // in the removed top, new ones included
  int cliques_recomputed = 0;      // back-substituted cliques
  int variables_relinearized = 0;
  bool batch = false;  // the whole tree was re-eliminated
  double time_s = 0.0;
};

class Isam2 {
 public:
  // Throws InvalidArgumentError if !options.Validate().empty().
  explicit Isam2(const Isam2Options& options = {});

  // Adds factors and new variables with their initial guesses, then
  // updates the estimate. Every key of a new factor must be a variable
  // already present or in `new_values`, of a kind the factor takes
  // (FactorTakesKinds). Throws InvalidArgumentError (unknown key, key given
  // twice, a kind the factor does not take) or IndeterminateSystemError (a
  // variable the factors do not fully constrain); in both cases the
  // smoother is left as it was before.
  Isam2UpdateResult Update(std::span<const Factor> new_factors,
                           const Values& new_values);
  Isam2UpdateResult Update(const FactorGraph& new_factors,
                           const Values& new_values) {
    return Update(std::span<const Factor>(new_factors.factors()), new_values);
  }
  // Relinearizes every variable at its current estimate and re-eliminates the
  // whole tree: one Gauss-Newton step over the whole graph.
  Isam2UpdateResult RelinearizeAll();
  // Forgets everything but the options; keeps allocated capacity.
  void Reset();
  // Frees what an update rebuilds on demand: the linearization cache and
  // the update scratch (issue 16: an idle session need hold only its graph,
  // Bayes tree and variables). The estimate, the tree and every later
  // update come out the same, bit for bit; the next update pays for
  // linearizing afresh what it re-eliminates.
  void ReleaseCaches();
  // Allocates room for `poses` poses and `factors` factors, so that growing
  // to them never reallocates (no latency spikes at powers of two).
  void Reserve(std::size_t poses, std::size_t factors);

  // θ ⊕ Δ for every variable, in insertion order.
  Values Estimate() const;
  // θ ⊕ Δ for one SE(2) pose. Throws NotFoundError, or InvalidArgumentError
  // for a variable of another kind.
  SE2 Estimate(Key key) const;
  // The same for one SE(3) pose.
  SE3 EstimatePose3(Key key) const;
  // θ ⊕ Δ for every SE(2) pose, in the order of their slots, into `poses`
  // (no map is built; by slot while every variable is a pose).
  void EstimatePoses(std::vector<SE2>* poses) const;
  // The same for every SE(3) pose.
  void EstimatePoses(std::vector<SE3>* poses) const;
  // Covariance of the tangent of `key` at the linearization point (dim ×
  // dim: 3×3 for an SE(2) pose, 2×2 for a 2D point).
  Eigen::MatrixXd MarginalCovariance(Key key) const;
  // The same for many keys, in their order: one top-down pass over the
  // whole tree (BayesTree::MarginalCovariances) for more than one key.
  std::vector<Eigen::MatrixXd> MarginalCovariances(
      const std::vector<Key>& keys) const;
  // A draw x̂ ⊕ R⁻¹ε (ε ~ N(0, I)) from the Gaussian posterior.
  Values SamplePosterior(Rng& rng) const;

  // Linearization access (for the adjoint gradient): the linearization
  // point, the deltas (a tangent vector over every slot, slot s's entries
  // at linearization_point().offset(s)) and the Bayes tree (R, S, d per
  // clique) by slot.
  const Values& linearization_point() const { return theta_; }
  const std::vector<double>& delta() const { return delta_; }
  const BayesTree& bayes_tree() const { return tree_; }
  const std::vector<Factor>& factors() const { return factors_; }
  std::size_t Slot(Key key) const { return theta_.Slot(key); }
  // 0.5 Σ ‖e‖²_Σ at the current estimate.
  double Error() const;

  std::size_t size() const { return theta_.size(); }
  const Isam2Options& options() const { return options_; }

  // Heap bytes held, by part (capacities, HeapBytes).
  struct Memory {
    std::size_t variables = 0;  // θ, Δ, the key ↔ slot maps
    std::size_t factors = 0;    // the factors, their slots, slot → factors
    std::size_t linearization = 0;  // cached linear factors (newest only)
    std::size_t bayes_tree = 0;     // cliques: R, S, d, cached marginals
    std::size_t bookkeeping = 0;    // stamps, ordering, update scratch
    std::size_t total() const {
      return variables + factors + linearization + bayes_tree + bookkeeping;
    }
  };
  Memory MemoryUse() const;

 private:
  // Work that one Update() shares between its steps; kept between updates
  // so that its buffers keep their capacity.
  struct UpdateState {
    std::size_t old_num_factors = 0;
    std::size_t old_num_slots = 0;
    std::size_t old_tangent_dim = 0;
    std::vector<std::uint32_t> new_factors;   // indices into factors_
    std::vector<std::uint32_t> relinearized;  // slots
    Values relinearized_theta;                // their θ before (key i: the
                                              // i-th), for rollback
    std::vector<double> relinearized_delta;   // their Δ before, in turn
    std::vector<std::uint32_t> marked;    // cliques to remove with ancestors
    std::vector<std::uint32_t> removed;   // slots to (re-)eliminate
    std::vector<std::uint32_t> orphans;   // cliques cut from removed parents
    std::vector<std::uint32_t> gathered;  // factors all inside `removed`
    std::vector<std::uint32_t> order;     // `removed` in elimination order
    bool batch = false;
    // Ordering scratch.
    std::vector<std::int32_t> group, row_ptr, row_vars, permutation;
  };

  // Reserve's two halves: the per-slot arrays (and the tree) for `poses`,
  // the per-factor arrays for `factors`.
  void ReserveSlots(std::size_t poses);
  void ReserveFactors(std::size_t factors);

  // Throws InvalidArgumentError for a key given twice or a factor on a key
  // that has no value.
  void ValidateUpdate(std::span<const Factor> new_factors,
                      const Values& new_values) const;
  // Throws InvalidArgumentError for a new factor on a variable of a kind it
  // does not take, after taking back the new values.
  void CheckNewFactorKinds(std::span<const Factor> new_factors,
                           const UpdateState& state);
  // Δ of the SE(2) pose at `slot`.
  Vector3 DeltaOfPose(std::size_t slot) const {
    return Eigen::Map<const Vector3>(delta_.data() + theta_.offset(slot));
  }
  // Algorithm 1, line by line.
  void AddFactorsAndValues(std::span<const Factor> new_factors,
                           const Values& new_values, UpdateState& state);
  void RelinearizeFluid(UpdateState& state);
  void RelinearizeAllSlots(UpdateState& state);
  void RelinearizeSlot(std::uint32_t slot, UpdateState& state);
  void MarkAffectedCliques(UpdateState& state);
  void RemoveTop(UpdateState& state);
  void GatherFactors(UpdateState& state);
  void OrderRemoved(UpdateState& state);
  void EliminateRemoved(UpdateState& state);
  void AttachOrphans(UpdateState& state);
  int BackSubstituteWildfire();
  template <typename Layout>
  int BackSubstituteWildfire(const Layout& layout);
  Isam2UpdateResult RunUpdate(std::span<const Factor> new_factors,
                              const Values& new_values, bool relinearize_all);
  void RollBack(UpdateState& state);
  void AdvanceStamp();

  // Factor f linearized at θ (from the cache when there).
  const LinearizedBlocks& Linearized(std::uint32_t f);
  // Add to the front being eliminated (front_H_, front_r_ at front_pos_)
  // factor f's blocks, or the marginal a child clique (eliminated before,
  // or an orphan) passed on.
  void AddLinearizedFactor(std::uint32_t f);
  // Whether factor f joins SE(2) poses only (3×3 blocks, cached).
  bool BetweenPoses(std::uint32_t f) const;
  // Adds whitened blocks of any sizes at front positions p0 (and p1).
  template <typename Blocks>
  void AddWhitenedBlocks(const Blocks& w, int p0, int p1, bool binary);
  void AddCachedMarginal(std::uint32_t child);
  // The front of slot v (its pending inputs at elimination position pos):
  // separator_ sorted by elimination order, front_pos_ set for each key.
  void CollectFrontKeys(std::uint32_t v, std::uint32_t pos);
  void EliminateOne(std::uint32_t slot);
  // Whether v's front is the Schur complement the clique eliminated just
  // before left in place (chain_: v is its parent, of dimension 6, and v's
  // front keys are that clique's separator): then v's front starts where
  // that one's separator did and that clique's marginal is not added again.
  bool ContinuesChain(std::uint32_t v) const;
  // EliminateOne's steps: the assembled front (front_dim_ rows) into slot
  // v's conditional and the marginal it passes on (D: v's dimension); the
  // error for a front that does not determine v; v linked into the tree.
  template <int D>
  void EliminateFront(std::uint32_t v);
  void EliminateFrontInPlace(std::uint32_t v);  // D = 6
  [[noreturn]] void ThrowIndeterminate(std::uint32_t v) const;
  void LinkClique(std::uint32_t v);

  Isam2Options options_;
  Values theta_;
  std::vector<double> delta_;
  std::vector<Factor> factors_;
  std::vector<std::array<std::uint32_t, 2>> factor_slots_;
  RecentLinearizations linear_;
  ListPool<std::uint32_t> slot_factors_;  // slot -> its factors
  BayesTree tree_;
  int update_count_ = 0;
  // Slots whose delta changed since the last relinearization check.
  std::vector<std::uint32_t> delta_touched_;

  // Per-slot scratch, valid for the stamp of the current update (32 bits:
  // 12 bytes per pose, not 24; AdvanceStamp clears them all on a wrap).
  std::uint32_t stamp_ = 0;
  std::vector<std::uint32_t> removed_stamp_;
  std::vector<std::uint32_t> touched_stamp_;
  std::vector<std::uint32_t> replaced_stamp_;
  std::vector<std::uint32_t> factor_stamp_;  // by factor
  UpdateState state_;
  ConstrainedOrdering ordering_;
  std::vector<std::int32_t> elim_pos_;
  std::vector<std::int32_t> front_pos_;
  // By elimination position: the factors (f ≥ 0) and orphans' or children's
  // marginals (−(clique + 1)) that go into that front.
  ListPool<std::int32_t> pending_;
  std::vector<std::uint32_t> stack_;
  std::vector<std::uint32_t> separator_;  // of the clique being eliminated
  int front_dim_ = 0;                     // its front's rows
  int front_offset_ = 0;  // its front's first row and column in front_H_
  // The SE(3) clique eliminated last, its Schur complement left in
  // front_H_ from row chain_offset_ (kNone: none).
  std::int32_t chain_ = Clique::kNone;
  int chain_offset_ = 0;
  Eigen::MatrixXd front_H_;
  Eigen::VectorXd front_r_;
};

}  // namespace sigmad
