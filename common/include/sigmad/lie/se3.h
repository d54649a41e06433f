// SE(3), rigid motions of space x = (t, R), t ∈ R³, R ∈ SO(3), acting as
// p ↦ R p + t.
//
// Tangent order: ξ = (ρ, φ) = (ρx, ρy, ρz, φx, φy, φz), translation first,
// then rotation, as SE(2)'s (ρx, ρy, φ) and as Solà et al. 2018. GTSAM's
// Pose3 orders its tangent the other way, (ω, v): rotation first. Sigmas,
// covariances and error vectors of sigmad's 3D factors are listed in
// sigmad's order (x, y, z, φx, φy, φz); to compare with GTSAM, swap the two
// 3-blocks (e_sigmad = (e_gtsam[3:6], e_gtsam[0:3]), Σ likewise by blocks).
// φ is axis times angle, not roll, pitch and yaw (the two agree to first
// order at the identity, up to the axes' order of application).
//
// Conventions (DESIGN.md §2): Exp and Log are the exact maps with the V(φ)
// matrix (Solà et al., "A micro Lie theory for state estimation in
// robotics", 2018, eq. 172-174); perturbations are on the right,
// x ⊕ ξ = x ∘ Exp(ξ) and y ⊖ x = Log(x⁻¹ ∘ y). Every function that can
// return a Jacobian takes optional outputs named J_out_in, derivatives with
// respect to right perturbations of the group arguments.
//
// The chart of the factors. A 3D factor's error is taken in this exact Log,
// e.g. the between (odom3) error e = Log(z⁻¹ ∘ xᵢ⁻¹ ∘ xⱼ) and the full-pose
// error e = Log(z⁻¹ ∘ xᵢ). GTSAM 4.3 is built with its default Pose3 chart
// (GTSAM_POSE3_EXPMAP), whose Local is the same exact Log, so its
// BetweenFactor<Pose3> error equals this one up to the tangent order above,
// and an error ½Σ‖e‖²_Σ compares number for number with GTSAM's on the same
// graph (sphere2500's optimum, issue 26). A cheaper chart, such as the
// product R³ × SO(3) (translation difference beside the rotation's Log),
// gives other error values wherever the error is not zero, so the two
// objectives would not compare; and the exact Log's Jacobians are the right
// Jacobians above, the same ones the retraction x ⊕ ξ uses.
//
// The wire and file form is [x y z qw qx qy qz] (Vector() / FromVector()),
// the quaternion within SO3::kQuaternionTolerance of unit norm.
#pragma once

#include <Eigen/Core>

#include "sigmad/lie/matrix_aliases.h"
#include "sigmad/lie/so3.h"

namespace sigmad {

class SE3 {
 public:
  SE3() : t_(Vector3::Zero()) {}
  SE3(const Vector3& t, const SO3& r) : t_(t), r_(r) {}

  // From [x y z qw qx qy qz]; the quaternion is checked and normalized by
  // SO3::FromQuaternion, and a NaN or infinite translation is refused
  // (InvalidArgumentError).
  static SE3 FromVector(const Vector7& v);
  // [x y z qw qx qy qz] with the canonical quaternion (qw ≥ 0): the file and
  // wire form, not a tangent vector.
  Vector7 Vector() const;

  double x() const { return t_.x(); }
  double y() const { return t_.y(); }
  double z() const { return t_.z(); }
  const Vector3& translation() const { return t_; }
  const SO3& rotation() const { return r_; }

  // Exp(ξ) = (V(φ) ρ, Exp(φ)) (eq. 172, V of eq. 174); J_out_xi = Jr(ξ).
  static SE3 Exp(const Vector6& xi, Matrix6* J_out_xi = nullptr);
  // Log(x) = (V(φ)⁻¹ t, Log(R)) with |φ| ≤ π (eq. 173); J_out_this =
  // Jr⁻¹(Log x).
  Vector6 Log(Matrix6* J_out_this = nullptr) const;

  // this ∘ other.
  SE3 Compose(const SE3& other, Matrix6* J_out_this = nullptr,
              Matrix6* J_out_other = nullptr) const;
  SE3 operator*(const SE3& other) const { return Compose(other); }
  SE3 Inverse(Matrix6* J_out_this = nullptr) const;
  // this⁻¹ ∘ other: the motion from this to other, in this frame.
  SE3 Between(const SE3& other, Matrix6* J_out_this = nullptr,
              Matrix6* J_out_other = nullptr) const;

  // x ⊕ ξ = x ∘ Exp(ξ).
  SE3 Retract(const Vector6& xi) const { return Compose(Exp(xi)); }
  // y ⊖ x = Log(x⁻¹ ∘ y), with x = *this.
  Vector6 LocalCoordinates(const SE3& y) const { return Between(y).Log(); }

  // R p + t: a point in this frame, in the parent frame
  // (J_out_this = [R, −R [p]×], J_out_p = R).
  Vector3 TransformFrom(const Vector3& p, Matrix36* J_out_this = nullptr,
                        Matrix3* J_out_p = nullptr) const;
  // R⁻¹ (p − t): a point of the parent frame, in this frame
  // (J_out_this = [−I, [R⁻¹(p − t)]×], J_out_p = R⁻¹).
  Vector3 TransformTo(const Vector3& p, Matrix36* J_out_this = nullptr,
                      Matrix3* J_out_p = nullptr) const;

  // Ad(x) = [R, [t]× R; 0, R], with x ∘ Exp(ξ) ∘ x⁻¹ = Exp(Ad(x) ξ).
  Matrix6 Adjoint() const;

  // Jr(ξ) = [Jr(φ), Q(−ρ, −φ); 0, Jr(φ)] (eq. 179-180, Q as there) and its
  // inverse [Jr⁻¹(φ), −Jr⁻¹(φ) Q(−ρ, −φ) Jr⁻¹(φ); 0, Jr⁻¹(φ)].
  static Matrix6 RightJacobian(const Vector6& xi);
  static Matrix6 RightJacobianInverse(const Vector6& xi);

 private:
  Vector3 t_;
  SO3 r_;
};

}  // namespace sigmad
