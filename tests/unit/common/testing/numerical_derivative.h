// Central-difference Jacobians on the Lie groups (SE(2), SO(3), SE(3)) and on
// vector spaces, the reference every analytic Jacobian is tested against.
#pragma once

#include <Eigen/Core>
#include <type_traits>
#include <utility>

#include "sigmad/lie/se2.h"

namespace sigmad::testing {

inline constexpr double kNumericStep = 1e-6;

// The tangent dimension of a group G: the size of its Log.
template <typename G>
inline constexpr int kTangentDim =
    decltype(std::declval<const G&>().Log())::RowsAtCompileTime;

// d f(x ⊕ δ) / dδ for f: G → R^m, by central differences.
template <int M, typename F, typename G>
Eigen::Matrix<double, M, kTangentDim<G>> NumericJacobian(F f, const G& x) {
  constexpr int kDim = kTangentDim<G>;
  using Tangent = Eigen::Matrix<double, kDim, 1>;
  Eigen::Matrix<double, M, kDim> J;
  for (int k = 0; k < kDim; ++k) {
    Tangent d = Tangent::Zero();
    d[k] = kNumericStep;
    J.col(k) = (f(x.Retract(d)) - f(x.Retract(-d))) / (2.0 * kNumericStep);
  }
  return J;
}

// d (f(x ⊕ δ) ⊖ f(x)) / dδ for f: G → H.
template <typename F, typename G>
auto NumericGroupJacobian(F f, const G& x) {
  const auto fx = f(x);
  constexpr int kOut = kTangentDim<std::remove_cvref_t<decltype(fx)>>;
  return NumericJacobian<kOut>(
      [&](const G& y) { return fx.LocalCoordinates(f(y)); }, x);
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
