#include "sigmad/graph/factor_graph.h"

#include <algorithm>

#include "sigmad/graph/factor_linearization.h"

namespace sigmad {

double FactorGraph::Error(const Values& values) const {
  double total = 0.0;
  for (const Factor& f : factors_) {
    const std::size_t s0 = values.Slot(f.keys[0]);
    const std::size_t s1 = f.arity() == 2 ? values.Slot(f.keys[1]) : s0;
    CheckFactorKinds(f, values, s0, s1);
    total += FactorCost(f, values, s0, s1);
  }
  return total;
}

std::vector<Key> FactorGraph::Keys() const {
  std::vector<Key> keys;
  keys.reserve(factors_.size() * 2);
  for (const Factor& f : factors_) {
    keys.push_back(f.keys[0]);
    if (f.arity() == 2) keys.push_back(f.keys[1]);
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

}  // namespace sigmad
