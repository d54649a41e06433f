// The one place a factor's error becomes least squares (DESIGN.md §4a): its
// error with the model's corrections (factor.h), whitened by its sigmas and
// reweighted by its robust kernel. iSAM2, the batch solver, the normal
// equations and every cost function call these, so that a kernel or a new
// correction is applied the same everywhere.
//
// Variables of several kinds (DESIGN.md §3a): a factor's blocks have the
// sizes of its error and of its variables' kinds, fixed at compile time per
// (type, kinds) by the one switch in VisitLinearized, so that the 2D path
// keeps its 3×3 kernels and a pose-to-landmark factor gets 2×3 and 2×2.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include "sigmad/graph/bearing_range_factor.h"
#include "sigmad/graph/factor.h"
#include "sigmad/graph/values.h"

namespace sigmad {

// A factor linearized at (x0, x1): with r = ‖Σ^{-1/2} e‖ and the IRLS weight
// w = ρ′(r)/r, A₀ = √w Σ^{-1/2} J₀, A₁ = √w Σ^{-1/2} J₁ (binary only) and
// b = √w Σ^{-1/2} e. Aᵀb is the exact gradient of ρ(r); AᵀA its Gauss-Newton
// Hessian. E error rows, D0 and D1 the tangent dimensions of the variables.
template <int E, int D0, int D1>
struct WhitenedBlocks {
  static constexpr int kRows = E;
  static constexpr int kDim0 = D0;
  static constexpr int kDim1 = D1;
  Eigen::Matrix<double, E, D0> A0 = Eigen::Matrix<double, E, D0>::Zero();
  Eigen::Matrix<double, E, D1> A1 = Eigen::Matrix<double, E, D1>::Zero();
  Eigen::Matrix<double, E, 1> b = Eigen::Matrix<double, E, 1>::Zero();
  double cost = 0.0;  // ρ(r)
};

// A factor between SE(2) poses: rows past dim() are 0.
using WhitenedFactor = WhitenedBlocks<3, 3, 3>;

// ρ(r) from r² = ‖Σ^{-1/2} e‖²; without a kernel exactly ½r², so that
// Gaussian models give the same bits as a plain least-squares cost.
double WhitenedCost(const RobustKernel& robust, double r2);

// Whitening and the kernel's weight, the same for every kind: e and its
// Jacobians (J1 null for a unary factor) into A₀, A₁, b.
template <int E, int D0, int D1>
WhitenedBlocks<E, D0, D1> Whiten(const Factor& factor,
                                 const Eigen::Matrix<double, E, 1>& e,
                                 const Eigen::Matrix<double, E, D0>& J0,
                                 const Eigen::Matrix<double, E, D1>* J1) {
  WhitenedBlocks<E, D0, D1> out;
  Eigen::Matrix<double, E, 1> row_scale =
      factor.noise.template InvSigmas<E>();  // Σ^{-1/2}
  const double r2 = row_scale.cwiseProduct(e).squaredNorm();
  out.cost = WhitenedCost(factor.robust(), r2);
  if (factor.robust().enabled()) {
    row_scale *= std::sqrt(factor.robust().Weight(std::sqrt(r2)));  // √w
  }
  out.b = row_scale.cwiseProduct(e);
  out.A0.noalias() = row_scale.asDiagonal() * J0;
  if (J1) out.A1.noalias() = row_scale.asDiagonal() * *J1;
  return out;
}

WhitenedFactor LinearizeFactor(const Factor& factor, const SE2& x0,
                               const SE2* x1);

// bearing_range from a pose to a 2D point: 2 rows, 3 and 2 columns.
WhitenedBlocks<2, 3, 2> LinearizeFactor(const Factor& factor, const SE2& x0,
                                        const Vector2& point);

// Factors on SE(3) poses, by the size of their error: odom3, between3
// (x1 their second pose), gps3, prior3 (x1 null); gps_xyz; gravity; range
// to a beacon and altitude. Unary ones leave A1 zero.
WhitenedBlocks<6, 6, 6> LinearizePose3Factor(const Factor& factor,
                                             const SE3& x0, const SE3* x1);
WhitenedBlocks<3, 6, 6> LinearizeGpsXyz(const Factor& factor, const SE3& x0);
WhitenedBlocks<2, 6, 6> LinearizeGravity(const Factor& factor, const SE3& x0);
WhitenedBlocks<1, 6, 6> LinearizeScalar3(const Factor& factor, const SE3& x0);

// The unwhitened error of a factor on SE(3) poses (x1 its second pose,
// null for a unary one), with its corrections; rows past dim() are 0.
Vector6 FactorError(const Factor& factor, const SE3& x0, const SE3* x1);

// Whether a factor of this type may have a variable of kind k0 first: an
// SE(2) pose for the 2D types, an SE(3) pose for the 3D ones, either for
// range.
constexpr bool FactorTakesFirstKind(FactorType type, VariableKind k0) {
  if (type == FactorType::kRange) {
    return k0 == VariableKind::kPose2 || k0 == VariableKind::kPose3;
  }
  return k0 == (FactorIs3d(type) ? VariableKind::kPose3 : VariableKind::kPose2);
}

// Whether a factor of this type may join variables of these kinds (k1 is
// ignored for a unary type): poses of its space only, but bearing_range's
// second variable may be a 2D point.
constexpr bool FactorTakesKinds(FactorType type, VariableKind k0,
                                VariableKind k1) {
  if (!FactorTakesFirstKind(type, k0)) return false;
  if (FactorArity(type) == 1) return true;
  return k1 == k0 ||
         (type == FactorType::kBearingRange && k1 == VariableKind::kPoint2);
}

// Throws InvalidArgumentError naming the factor and the variable unless the
// variables at slots slot0, slot1 are of kinds the factor takes (see
// FactorTakesKinds). Nothing to check while every variable is a pose.
void CheckFactorKinds(const Factor& factor, const Values& values,
                      std::size_t slot0, std::size_t slot1);

// Calls visit(blocks) with the factor linearized at the variables of
// `values` at slots s0 and s1 (s1 = s0 for a unary factor), the blocks of
// the sizes of its kinds. The kinds must be ones the factor takes.
template <typename Visit>
void VisitLinearized3(const Factor& factor, const SE3& x0, const SE3* x1,
                      Visit&& visit) {
  switch (factor.type) {
    case FactorType::kGpsXyz:
      visit(LinearizeGpsXyz(factor, x0));
      return;
    case FactorType::kGravity:
      visit(LinearizeGravity(factor, x0));
      return;
    case FactorType::kRange:
    case FactorType::kAltitude:
      visit(LinearizeScalar3(factor, x0));
      return;
    default:
      visit(LinearizePose3Factor(factor, x0, x1));
  }
}

template <typename Visit>
void VisitLinearized(const Factor& factor, const Values& values, std::size_t s0,
                     std::size_t s1, Visit&& visit) {
  if (!values.all_poses() && values.kind(s0) == VariableKind::kPose3) {
    VisitLinearized3(factor, values.pose3_at_slot(s0),
                     factor.arity() == 2 ? &values.pose3_at_slot(s1) : nullptr,
                     visit);
    return;
  }
  if (!values.all_poses() && values.kind(s1) == VariableKind::kPoint2) {
    visit(LinearizeFactor(factor, values.pose_at_slot(s0),
                          values.point2_at_slot(s1)));
    return;
  }
  visit(LinearizeFactor(
      factor, values.pose_at_slot(s0),
      factor.arity() == 2 ? &values.pose_at_slot(s1) : nullptr));
}

// The exact gradient of ρ at (x0, x1): [A₀ᵀb; A₁ᵀb] (the second half 0 for
// a unary factor); `cost`, if given, gets ρ.
Eigen::Matrix<double, 6, 1> FactorCostGradient(const Factor& factor,
                                               const SE2& x0, const SE2* x1,
                                               double* cost = nullptr);

// The same for a factor on SE(3) poses: 12 entries, the second 6 zero for a
// unary factor.
Eigen::Matrix<double, 12, 1> FactorCostGradient(const Factor& factor,
                                                const SE3& x0, const SE3* x1,
                                                double* cost = nullptr);

// The unwhitened error of a factor at its variables in `values` (by key),
// of any kinds it takes (a landmark read as an SE(2) pose at it, as the
// MLE and LEO read it); rows past dim() are 0. Throws as Values::Slot and
// CheckFactorKinds do.
Vector6 FactorErrorAt(const Factor& factor, const Values& values);

// ρ(‖Σ^{-1/2} e(x0, x1)‖): ½‖e‖²_Σ without a kernel.
double FactorCost(const Factor& factor, const SE2& x0, const SE2* x1);
// The same at the variables of `values` at slots s0, s1, of any kinds the
// factor takes.
double FactorCost(const Factor& factor, const Values& values, std::size_t s0,
                  std::size_t s1);

}  // namespace sigmad
