// SO(3), rotations of space, stored as a unit quaternion q = (w, x, y, z).
//
// Why a quaternion and not a rotation matrix: it is what g2o files and the
// wire carry ([x y z qw qx qy qz]), so reading and writing is exact; 4
// doubles instead of 9 keep an SE(3) pose at 7 doubles, the size of a
// factor's measurement payload (DESIGN.md §3a); composing costs 16
// multiplies instead of 27 and re-normalizing is one scaling; and Log from
// the quaternion, 2·atan2(|v|, w), keeps its precision at every angle up to
// a half turn, where the matrix form (acos of the trace) loses half the
// digits. The matrix is built (about 30 flops) where a Jacobian needs it.
//
// Conventions (DESIGN.md §2): tangent vectors φ ∈ R³ (axis times angle);
// perturbations are on the right, R ⊕ φ = R ∘ Exp(φ) and S ⊖ R =
// Log(R⁻¹ ∘ S); optional Jacobian outputs are named J_out_in and are
// derivatives with respect to right perturbations of the group arguments.
// Equation numbers are those of Solà et al., "A micro Lie theory for state
// estimation in robotics" (2018, arXiv:1812.01537).
//
// q and −q are the same rotation: the stored sign is whatever the last
// operation produced; Quaternion() returns the canonical one (w ≥ 0), and
// Log takes that hemisphere, so |Log(R)| ≤ π. Compose does not re-normalize
// (the norm drifts by about 1e-16 per product; Log is insensitive to the
// norm, and Exp, FromQuaternion and FromRollPitchYaw produce unit ones).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sigmad/lie/matrix_aliases.h"

namespace sigmad {

class SO3 {
 public:
  // A quaternion's norm may differ from 1 by at most this much (relative,
  // |‖q‖ − 1| ≤ kQuaternionTolerance) to be accepted and normalized. 1e-5
  // accepts every quaternion written with 6 significant digits (g2o's
  // default: rounding moves the norm by at most 1e-6) with a margin of 10,
  // and float32 quaternions (about 1e-7), while a quaternion that is not a
  // unit one by construction (Euler angles, a zero, a typo) is refused.
  static constexpr double kQuaternionTolerance = 1e-5;

  SO3() : q_(1.0, 0.0, 0.0, 0.0) {}

  // From (w, x, y, z) with |‖q‖ − 1| ≤ kQuaternionTolerance, normalized.
  // Throws InvalidArgumentError naming the norm otherwise (and for NaN or
  // infinite components).
  static SO3 FromQuaternion(double w, double x, double y, double z);
  // R = Rz(yaw) Ry(pitch) Rx(roll): the ZYX (aerospace) convention, a body
  // rolled about its x axis, then pitched about y, then yawed about z, all
  // angles in radians, right-handed (a positive pitch tilts the nose, the
  // body's +x, down towards −z).
  static SO3 FromRollPitchYaw(double roll, double pitch, double yaw);
  // (roll, pitch, yaw) with FromRollPitchYaw(r, p, y) = *this, roll and yaw in
  // [−π, π], pitch in [−π/2, π/2]. At pitch = ±π/2 (gimbal lock) only
  // roll − yaw (or roll + yaw) is determined; the split returned is valid.
  Vector3 RollPitchYaw() const;

  // The unit quaternion with w ≥ 0 (at w = 0, the first nonzero of x, y, z
  // is positive): one representative per rotation.
  Eigen::Quaterniond Quaternion() const;
  // The rotation matrix R.
  Matrix3 Matrix() const { return q_.toRotationMatrix(); }

  // Exp(φ), as a quaternion (cos(θ/2), sin(θ/2) φ/θ) with θ = |φ|;
  // J_out_phi = Jr(φ).
  static SO3 Exp(const Vector3& phi, Matrix3* J_out_phi = nullptr);
  // Log(R) = θ u with θ = 2 atan2(|v|, w) in [0, π] on the w ≥ 0 hemisphere
  // and u = v / |v| (well conditioned at θ → 0 and θ → π);
  // J_out_this = Jr⁻¹(Log R).
  Vector3 Log(Matrix3* J_out_this = nullptr) const;

  // this ∘ other.
  SO3 Compose(const SO3& other, Matrix3* J_out_this = nullptr,
              Matrix3* J_out_other = nullptr) const;
  SO3 operator*(const SO3& other) const { return Compose(other); }
  SO3 Inverse(Matrix3* J_out_this = nullptr) const;
  // this⁻¹ ∘ other.
  SO3 Between(const SO3& other, Matrix3* J_out_this = nullptr,
              Matrix3* J_out_other = nullptr) const;

  // R ⊕ φ = R ∘ Exp(φ).
  SO3 Retract(const Vector3& phi) const { return Compose(Exp(phi)); }
  // S ⊖ R = Log(R⁻¹ ∘ S), with R = *this.
  Vector3 LocalCoordinates(const SO3& s) const { return Between(s).Log(); }

  // R p (J_out_this = −R [p]×, J_out_p = R).
  Vector3 Rotate(const Vector3& p, Matrix3* J_out_this = nullptr,
                 Matrix3* J_out_p = nullptr) const;
  // R⁻¹ p (J_out_this = [R⁻¹ p]×, J_out_p = R⁻¹).
  Vector3 Unrotate(const Vector3& p, Matrix3* J_out_this = nullptr,
                   Matrix3* J_out_p = nullptr) const;

  // Ad(R) = R, with R ∘ Exp(φ) ∘ R⁻¹ = Exp(R φ).
  Matrix3 Adjoint() const { return Matrix(); }

  // Jr(φ) (eq. 143) and Jr⁻¹(φ) (eq. 144); Jl(φ) = Jr(−φ) = Jr(φ)ᵀ (eq.
  // 145).
  static Matrix3 RightJacobian(const Vector3& phi);
  static Matrix3 RightJacobianInverse(const Vector3& phi);

  // [φ]×, the skew-symmetric matrix with [φ]× p = φ × p, and its inverse on
  // skew-symmetric matrices.
  static Matrix3 Hat(const Vector3& phi);
  static Vector3 Vee(const Matrix3& m);

 private:
  // SE3 builds its rotation from the terms of its own Exp and reads the
  // quaternion for its Log, without a second trigonometric evaluation.
  friend class SE3;

  explicit SO3(const Eigen::Quaterniond& q) : q_(q) {}

  Eigen::Quaterniond q_;
};

}  // namespace sigmad
