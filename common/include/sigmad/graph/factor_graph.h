// A nonlinear factor graph over SE(2) poses.
#pragma once

#include <cstddef>
#include <vector>

#include "sigmad/graph/factor.h"
#include "sigmad/graph/values.h"

namespace sigmad {

class FactorGraph {
 public:
  FactorGraph() = default;
  explicit FactorGraph(std::vector<Factor> factors)
      : factors_(std::move(factors)) {}

  void Add(const Factor& factor) { factors_.push_back(factor); }
  void Reserve(std::size_t n) { factors_.reserve(n); }
  std::size_t size() const { return factors_.size(); }
  bool empty() const { return factors_.empty(); }
  const Factor& operator[](std::size_t i) const { return factors_[i]; }
  Factor& operator[](std::size_t i) { return factors_[i]; }
  const std::vector<Factor>& factors() const { return factors_; }
  auto begin() const { return factors_.begin(); }
  auto end() const { return factors_.end(); }

  // 0.5 Σ ‖e‖²_Σ. Throws NotFoundError if a factor's key has no value.
  double Error(const Values& values) const;
  // Every key some factor touches, each once, ascending.
  std::vector<Key> Keys() const;

 private:
  std::vector<Factor> factors_;
};

}  // namespace sigmad
