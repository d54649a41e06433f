// The property checks every Lie group's tests share: the group axioms,
// Retract against LocalCoordinates, the adjoint, and the Jacobians against
// central differences (Exp's Jr, Log's Jr⁻¹, compose, inverse, between) with
// Jr · Jr⁻¹ = I. G is SO3 or SE3 (any group with the same members).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <vector>

#include "numerical_derivative.h"

namespace sigmad::testing {

template <typename G>
using TangentOf = Eigen::Matrix<double, kTangentDim<G>, 1>;
template <typename G>
using JacobianOf = Eigen::Matrix<double, kTangentDim<G>, kTangentDim<G>>;

// |a ⊖ b|∞ ≤ tol.
template <typename G>
::testing::AssertionResult ElementsNear(const G& a, const G& b, double tol) {
  const double d = a.LocalCoordinates(b).template lpNorm<Eigen::Infinity>();
  if (d <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "Log " << a.Log().transpose() << " vs " << b.Log().transpose()
         << ", |a ⊖ b|∞ = " << d;
}

// On consecutive triples: associativity, inverses on both sides, Between as
// x⁻¹ ∘ y, and the identity (exactly).
template <typename G>
void ExpectGroupAxioms(const std::vector<G>& elements, double tol) {
  for (std::size_t i = 0; i + 2 < elements.size(); ++i) {
    const G &a = elements[i], &b = elements[i + 1], &c = elements[i + 2];
    EXPECT_TRUE(ElementsNear((a * b) * c, a * (b * c), tol));
    EXPECT_TRUE(ElementsNear(a * a.Inverse(), G(), tol));
    EXPECT_TRUE(ElementsNear(a.Inverse() * a, G(), tol));
    EXPECT_TRUE(ElementsNear(a.Between(b), a.Inverse() * b, tol));
    EXPECT_TRUE(ElementsNear(G() * a, a, 0.0));
  }
}

// x ⊕ ξ ⊖ x = ξ and x ∘ Exp(ξ) ∘ x⁻¹ = Exp(Ad(x) ξ), pairing the i-th element
// with the i-th tangent.
template <typename G>
void ExpectRetractAndAdjoint(const std::vector<G>& elements,
                             const std::vector<TangentOf<G>>& tangents,
                             double retract_tol, double adjoint_tol) {
  for (std::size_t i = 0; i < std::min(elements.size(), tangents.size()); ++i) {
    const G& x = elements[i];
    const TangentOf<G>& xi = tangents[i];
    EXPECT_LE((x.LocalCoordinates(x.Retract(xi)) - xi).norm(), retract_tol)
        << xi.transpose();
    EXPECT_TRUE(ElementsNear(x * G::Exp(xi) * x.Inverse(),
                             G::Exp(x.Adjoint() * xi), adjoint_tol));
  }
}

template <typename G>
void ExpectExpJacobianIsNumeric(const std::vector<TangentOf<G>>& tangents,
                                double tol) {
  constexpr int kDim = kTangentDim<G>;
  for (const TangentOf<G>& xi : tangents) {
    JacobianOf<G> J;
    const G x = G::Exp(xi, &J);
    const JacobianOf<G> numeric = NumericVectorJacobian<kDim, kDim>(
        [&](const TangentOf<G>& v) { return x.LocalCoordinates(G::Exp(v)); },
        xi);
    EXPECT_TRUE(J.isApprox(numeric, tol)) << xi.transpose();
  }
}

// skip(x): elements too close to a half turn, where Log jumps and a step of
// the central difference would cross it.
template <typename G, typename Skip>
void ExpectLogJacobianIsNumeric(const std::vector<G>& elements, Skip skip,
                                double tol) {
  for (const G& x : elements) {
    if (skip(x)) continue;
    JacobianOf<G> J;
    x.Log(&J);
    const JacobianOf<G> numeric =
        NumericJacobian<kTangentDim<G>>([](const G& y) { return y.Log(); }, x);
    EXPECT_TRUE(J.isApprox(numeric, tol)) << x.Log().transpose();
  }
}

template <typename G>
void ExpectRightJacobianInverseInverts(
    const std::vector<TangentOf<G>>& tangents, double tol) {
  for (const TangentOf<G>& xi : tangents) {
    EXPECT_TRUE((G::RightJacobian(xi) * G::RightJacobianInverse(xi))
                    .isApprox(JacobianOf<G>::Identity(), tol))
        << xi.transpose();
  }
}

// Compose, Inverse and Between of consecutive elements.
template <typename G>
void ExpectGroupOperationJacobiansAreNumeric(const std::vector<G>& elements,
                                             double tol) {
  for (std::size_t i = 0; i + 1 < elements.size(); ++i) {
    const G &a = elements[i], &b = elements[i + 1];
    JacobianOf<G> J_ab_a, J_ab_b, J_inv_a, J_bt_a, J_bt_b;
    a.Compose(b, &J_ab_a, &J_ab_b);
    a.Inverse(&J_inv_a);
    a.Between(b, &J_bt_a, &J_bt_b);
    EXPECT_TRUE(J_ab_a.isApprox(
        NumericGroupJacobian([&](const G& x) { return x * b; }, a), tol));
    EXPECT_TRUE(J_ab_b.isApprox(
        NumericGroupJacobian([&](const G& x) { return a * x; }, b), tol));
    EXPECT_TRUE(J_inv_a.isApprox(
        NumericGroupJacobian([](const G& x) { return x.Inverse(); }, a), tol));
    EXPECT_TRUE(J_bt_a.isApprox(
        NumericGroupJacobian([&](const G& x) { return x.Between(b); }, a),
        tol));
    EXPECT_TRUE(J_bt_b.isApprox(
        NumericGroupJacobian([&](const G& x) { return a.Between(x); }, b),
        tol));
  }
}

}  // namespace sigmad::testing
