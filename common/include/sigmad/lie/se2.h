// SE(2), planar rigid motions x = (t, R) acting as p ↦ R p + t.
//
// Conventions (DESIGN.md §2): tangent vectors ξ = (ρx, ρy, φ); Exp and Log are
// the exact maps with the V(φ) matrix; perturbations are on the right,
// x ⊕ ξ = x ∘ Exp(ξ) and y ⊖ x = Log(x⁻¹ ∘ y). Every function that can
// return a Jacobian takes optional outputs named J_out_in, derivatives with
// respect to right perturbations of the group arguments (Solà et al., "A
// micro Lie theory for state estimation in robotics", 2018).
#pragma once

#include <Eigen/Core>

#include "sigmad/lie/matrix_aliases.h"
#include "sigmad/lie/so2.h"

namespace sigmad {

class SE2 {
 public:
  SE2() : t_(Vector2::Zero()) {}
  SE2(double x, double y, double theta) : t_(x, y), r_(theta) {}
  SE2(const Vector2& t, const SO2& r) : t_(t), r_(r) {}

  double x() const { return t_.x(); }
  double y() const { return t_.y(); }
  double theta() const { return r_.angle(); }
  const Vector2& translation() const { return t_; }
  const SO2& rotation() const { return r_; }
  // (x, y, θ) with θ in [-π, π]: the file and wire form, not a tangent vector.
  Vector3 Vector() const { return {t_.x(), t_.y(), theta()}; }

  // Exp(ξ) = (V(φ) ρ, R(φ)); J_out_xi is the right Jacobian Jr(ξ).
  static SE2 Exp(const Vector3& xi, Matrix3* J_out_xi = nullptr);
  // Log(x) = (V(φ)⁻¹ t, φ) with φ in [-π, π]; J_out_this = Jr⁻¹(Log x).
  Vector3 Log(Matrix3* J_out_this = nullptr) const;

  // this ∘ other.
  SE2 Compose(const SE2& other, Matrix3* J_out_this = nullptr,
              Matrix3* J_out_other = nullptr) const;
  SE2 operator*(const SE2& other) const { return Compose(other); }
  SE2 Inverse(Matrix3* J_out_this = nullptr) const;
  // this⁻¹ ∘ other: the motion from this to other, in this frame.
  SE2 Between(const SE2& other, Matrix3* J_out_this = nullptr,
              Matrix3* J_out_other = nullptr) const;

  // x ⊕ ξ = x ∘ Exp(ξ).
  SE2 Retract(const Vector3& xi) const { return Compose(Exp(xi)); }
  // y ⊖ x = Log(x⁻¹ ∘ y), with x = *this.
  Vector3 LocalCoordinates(const SE2& y) const { return Between(y).Log(); }

  // R p + t.
  Vector2 TransformFrom(const Vector2& p, Matrix23* J_out_this = nullptr,
                        Matrix2* J_out_p = nullptr) const;

  // Ad(x), with x ∘ Exp(ξ) ∘ x⁻¹ = Exp(Ad(x) ξ).
  Matrix3 Adjoint() const;

  // Jr(ξ) and its inverse (Solà et al. 2018, eq. 163).
  static Matrix3 RightJacobian(const Vector3& xi);
  static Matrix3 RightJacobianInverse(const Vector3& xi);

 private:
  Vector2 t_;
  SO2 r_;
};

}  // namespace sigmad
