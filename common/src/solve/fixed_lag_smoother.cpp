#include "sigmad/solve/fixed_lag_smoother.h"

#include <algorithm>
#include <chrono>
#include <vector>

#include "sigmad/error.h"

namespace sigmad {
namespace {

Key MinKey(const Factor& f) {
  return f.arity() == 2 ? std::min(f.keys[0], f.keys[1]) : f.keys[0];
}

}  // namespace

std::string FixedLagOptions::Validate() const {
  if (lag == 1) return "lag: 0 (keep every pose) or at least 2";
  return "";
}

FixedLagSmoother::FixedLagSmoother(const Isam2Options& isam2,
                                   const FixedLagOptions& lag)
    : lag_(lag), window_(isam2) {
  if (const std::string error = lag.Validate(); !error.empty()) {
    throw InvalidArgumentError(error);
  }
}

Isam2UpdateResult FixedLagSmoother::Update(std::span<const Factor> new_factors,
                                           const Values& new_values) {
  for (const Factor& f : new_factors) {
    if (MinKey(f) < first_kept_) {
      throw InvalidArgumentError(
          "pose " + std::to_string(MinKey(f)) +
          " was marginalized (the fixed-lag smoother keeps poses from " +
          std::to_string(first_kept_) + " on)");
    }
  }
  Isam2UpdateResult result = window_.Update(new_factors, new_values);
  if (lag_.lag != 0 && window_.size() >= lag_.lag + lag_.BatchOrDefault()) {
    const auto start = std::chrono::steady_clock::now();
    try {
      Marginalize();
    } catch (const IndeterminateSystemError&) {
      // The dropped factors alone leave a pose free (a pose held only by a
      // later factor): keep the window whole and try again next update.
    }
    result.time_s +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
  }
  return result;
}

Key FixedLagSmoother::CleanCut(Key cut) const {
  // Each pass moves the cut below every factor that crosses it; the
  // factors of a stream are few per pose, so this ends in a pass or two.
  for (bool moved = true; moved && cut > first_kept_;) {
    moved = false;
    for (const Factor& f : window_.factors()) {
      const Key lo = MinKey(f);
      if (lo < cut && f.NewestKey() > cut) {
        cut = lo;
        moved = true;
      }
    }
  }
  return cut;
}

void FixedLagSmoother::Marginalize() {
  const Values estimate = window_.Estimate();
  const Key newest =
      *std::max_element(estimate.keys().begin(), estimate.keys().end());
  const Key cut = CleanCut(newest + 1 - lag_.lag);
  if (cut <= first_kept_) return;  // a factor spans the whole window

  std::vector<Factor> dropped;
  std::vector<Factor> kept(1);  // kept[0]: the marginal prior
  for (const Factor& f : window_.factors()) {
    (MinKey(f) < cut ? dropped : kept).push_back(f);
  }
  kept[0] = MarginalPrior(dropped, estimate, cut, window_.options());

  // The window anew, from where the estimates are now.
  Values values;
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    if (estimate.keys()[i] >= cut) {
      values.Insert(estimate.keys()[i], estimate.poses()[i]);
    }
  }
  Isam2 window(window_.options());
  window.Update(kept, values);

  window_ = std::move(window);
  marginalized_poses_ += static_cast<std::size_t>(cut - first_kept_);
  marginalized_factors_ += dropped.size();
  ++marginalizations_;
  first_kept_ = cut;
}

Factor MarginalPrior(std::span<const Factor> factors, const Values& guess,
                     Key key, const Isam2Options& options) {
  Values values;
  for (const Factor& f : factors) {
    for (int k = 0; k < f.arity(); ++k) {
      if (!values.Contains(f.keys[k])) {
        values.Insert(f.keys[k], guess.At(f.keys[k]));
      }
    }
  }
  Isam2 part(options);
  part.Update(factors, values);
  part.RelinearizeAll();
  part.RelinearizeAll();
  return Factor::Prior(key, part.Estimate(key), part.MarginalCovariance(key));
}

}  // namespace sigmad
