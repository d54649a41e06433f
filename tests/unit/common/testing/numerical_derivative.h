// Central-difference Jacobians on SE(2) and vector spaces, the reference every
// analytic Jacobian is tested against.
#pragma once

#include <Eigen/Core>

#include "sigmad/lie/se2.h"

namespace sigmad::testing {

inline constexpr double kNumericStep = 1e-6;

// d f(x ⊕ δ) / dδ for f: SE2 → R^m, by central differences.
template <int M, typename F>
Eigen::Matrix<double, M, 3> NumericJacobian(F f, const SE2& x) {
  Eigen::Matrix<double, M, 3> J;
  for (int k = 0; k < 3; ++k) {
    Vector3 d = Vector3::Zero();
    d[k] = kNumericStep;
    J.col(k) = (f(x.Retract(d)) - f(x.Retract(-d))) / (2.0 * kNumericStep);
  }
  return J;
}

// d (f(x ⊕ δ) ⊖ f(x)) / dδ for f: SE2 → SE2.
template <typename F>
Matrix3 NumericGroupJacobian(F f, const SE2& x) {
  const SE2 fx = f(x);
  return NumericJacobian<3>(
      [&](const SE2& y) { return fx.LocalCoordinates(f(y)); }, x);
}

// d f(v) / dv for f: R^N → R^M.
template <int M, int N, typename F>
Eigen::Matrix<double, M, N> NumericVectorJacobian(
    F f, const Eigen::Matrix<double, N, 1>& v) {
  Eigen::Matrix<double, M, N> J;
  for (int k = 0; k < N; ++k) {
    Eigen::Matrix<double, N, 1> d = Eigen::Matrix<double, N, 1>::Zero();
    d[k] = kNumericStep;
    J.col(k) = (f(v + d) - f(v - d)) / (2.0 * kNumericStep);
  }
  return J;
}

}  // namespace sigmad::testing
