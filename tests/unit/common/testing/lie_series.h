// Power series of matrix functions in long double, the independent reference
// the closed forms of SO(3) and SE(3) are checked against: Exp is
// Σ Aᵏ/k! of the hat matrix and the right Jacobian Σ (−ad)ᵏ/(k+1)!.
#pragma once

#include <Eigen/Core>

namespace sigmad::testing {

// Σₖ Aᵏ / (k + offset)!, summed in long double until the terms vanish (100
// terms: enough for ‖A‖ up to about 15).
template <int N>
Eigen::Matrix<double, N, N> FactorialSeries(
    const Eigen::Matrix<double, N, N>& a, int offset) {
  using M = Eigen::Matrix<long double, N, N>;
  const M al = a.template cast<long double>();
  long double factorial = 1.0L;
  for (int i = 2; i <= offset; ++i) factorial *= i;
  M term = M::Identity() / factorial;
  M sum = term;
  for (int k = 1; k < 100; ++k) {
    term = (term * al / static_cast<long double>(k + offset)).eval();
    sum += term;
  }
  return sum.template cast<double>();
}

}  // namespace sigmad::testing
