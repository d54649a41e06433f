#include "sigmad/graph/factor_graph.h"

#include <algorithm>

#include "sigmad/graph/factor_linearization.h"

namespace sigmad {

double FactorGraph::Error(const Values& values) const {
  double total = 0.0;
  for (const Factor& f : factors_) {
    const SE2& x0 = values.At(f.keys[0]);
    const SE2* x1 = f.arity() == 2 ? &values.At(f.keys[1]) : nullptr;
    total += FactorCost(f, x0, x1);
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
