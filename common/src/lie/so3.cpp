#include "sigmad/lie/so3.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "lie/rotation_coefficients.h"
#include "sigmad/error.h"

namespace sigmad {
namespace {

using lie_internal::ComputeRotationCoefficients;
using lie_internal::InverseCoefficient;
using lie_internal::RotationCoefficients;

std::string FormatNumber(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.9g", x);
  return buffer;
}

}  // namespace

SO3 SO3::FromQuaternion(double w, double x, double y, double z) {
  const double norm = std::sqrt(w * w + x * x + y * y + z * z);
  // Written so that NaN fails the test.
  if (!(std::abs(norm - 1.0) <= kQuaternionTolerance)) {
    throw InvalidArgumentError("quaternion (w, x, y, z) = (" + FormatNumber(w) +
                               ", " + FormatNumber(x) + ", " + FormatNumber(y) +
                               ", " + FormatNumber(z) + ") has norm " +
                               FormatNumber(norm) +
                               ": a rotation needs norm 1 within " +
                               FormatNumber(kQuaternionTolerance));
  }
  return SO3(Eigen::Quaterniond(w / norm, x / norm, y / norm, z / norm));
}

SO3 SO3::FromRollPitchYaw(double roll, double pitch, double yaw) {
  // q = qz(yaw) ⊗ qy(pitch) ⊗ qx(roll), multiplied out.
  const double cr = std::cos(0.5 * roll), sr = std::sin(0.5 * roll);
  const double cp = std::cos(0.5 * pitch), sp = std::sin(0.5 * pitch);
  const double cy = std::cos(0.5 * yaw), sy = std::sin(0.5 * yaw);
  return SO3(Eigen::Quaterniond(cy * cp * cr + sy * sp * sr,  //
                                cy * cp * sr - sy * sp * cr,  //
                                cy * sp * cr + sy * cp * sr,  //
                                sy * cp * cr - cy * sp * sr));
}

Vector3 SO3::RollPitchYaw() const {
  // From R = Rz Ry Rx: R₂₀ = −sin p, R₁₀ = cos p sin y, R₀₀ = cos p cos y.
  // Pitch by atan2 of −R₂₀ against the norm of (R₀₀, R₁₀), which keeps full
  // precision near ±π/2 where asin(−R₂₀) would not. Yaw is ill conditioned
  // there (both of its arguments are cos p small), so roll is not read off
  // R₂₁ and R₂₂ (as small) but from what is left, Rx(roll) =
  // (Rz(yaw) Ry(pitch))⁻¹ R: whatever yaw came out, roll completes it, and
  // the three angles rebuild R to rounding even at gimbal lock.
  const double w = q_.w(), x = q_.x(), y = q_.y(), z = q_.z();
  const double r00 = 1.0 - 2.0 * (y * y + z * z);
  const double r10 = 2.0 * (x * y + w * z);
  const double r20 = 2.0 * (x * z - w * y);
  const double cos_pitch = std::hypot(r00, r10);
  const double pitch = std::atan2(-r20, cos_pitch);
  const double yaw = cos_pitch > 0.0 ? std::atan2(r10, r00) : 0.0;
  const Eigen::Quaterniond rest =
      FromRollPitchYaw(0.0, pitch, yaw).q_.conjugate() * q_;
  // rest = ±(cos(r/2), sin(r/2), 0, 0); on its w ≥ 0 side r ∈ [−π, π].
  const double sign = rest.w() < 0.0 ? -1.0 : 1.0;
  const double roll = 2.0 * std::atan2(sign * rest.x(), sign * rest.w());
  return {roll, pitch, yaw};
}

Eigen::Quaterniond SO3::Quaternion() const {
  const double n = q_.norm();
  Eigen::Quaterniond q(q_.w() / n, q_.x() / n, q_.y() / n, q_.z() / n);
  bool flip = q.w() < 0.0;
  if (q.w() == 0.0) {
    // The half turn: the sign of the first nonzero vector component.
    flip = q.x() < 0.0 ||
           (q.x() == 0.0 && (q.y() < 0.0 || (q.y() == 0.0 && q.z() < 0.0)));
  }
  if (flip) q.coeffs() = -q.coeffs();
  return q;
}

SO3 SO3::Exp(const Vector3& phi, Matrix3* J_out_phi) {
  const RotationCoefficients k = ComputeRotationCoefficients(phi.squaredNorm());
  if (J_out_phi) *J_out_phi = RightJacobian(phi);
  const Vector3 v = k.sin_half_over_theta * phi;
  return SO3(Eigen::Quaterniond(k.cos_half, v.x(), v.y(), v.z()));
}

Vector3 SO3::Log(Matrix3* J_out_this) const {
  const Vector3 phi = lie_internal::LogOfQuaternion(q_).phi;
  if (J_out_this) *J_out_this = RightJacobianInverse(phi);
  return phi;
}

SO3 SO3::Compose(const SO3& other, Matrix3* J_out_this,
                 Matrix3* J_out_other) const {
  // d(R S)/dR = Ad(S⁻¹) = Sᵀ, d(R S)/dS = I.
  if (J_out_this) *J_out_this = other.Matrix().transpose();
  if (J_out_other) J_out_other->setIdentity();
  return SO3(q_ * other.q_);
}

SO3 SO3::Inverse(Matrix3* J_out_this) const {
  // d(R⁻¹)/dR = −Ad(R) = −R.
  if (J_out_this) *J_out_this = -Matrix();
  return SO3(q_.conjugate());
}

SO3 SO3::Between(const SO3& other, Matrix3* J_out_this,
                 Matrix3* J_out_other) const {
  const SO3 out(q_.conjugate() * other.q_);
  // d(R⁻¹S)/dR = −Ad((R⁻¹S)⁻¹) = −(R⁻¹S)ᵀ, d(R⁻¹S)/dS = I.
  if (J_out_this) *J_out_this = -out.Matrix().transpose();
  if (J_out_other) J_out_other->setIdentity();
  return out;
}

Vector3 SO3::Rotate(const Vector3& p, Matrix3* J_out_this,
                    Matrix3* J_out_p) const {
  // R Exp(δ) p ≈ R (p + δ × p) = R p − R [p]× δ.
  if (J_out_this || J_out_p) {
    const Matrix3 r = Matrix();
    if (J_out_this) *J_out_this = -r * Hat(p);
    if (J_out_p) *J_out_p = r;
  }
  return q_ * p;
}

Vector3 SO3::Unrotate(const Vector3& p, Matrix3* J_out_this,
                      Matrix3* J_out_p) const {
  // (R Exp(δ))⁻¹ p = Exp(−δ) R⁻¹ p ≈ R⁻¹p − δ × R⁻¹p = R⁻¹p + [R⁻¹p]× δ.
  const Vector3 out = q_.conjugate() * p;
  if (J_out_this) *J_out_this = Hat(out);
  if (J_out_p) *J_out_p = Matrix().transpose();
  return out;
}

Matrix3 SO3::RightJacobian(const Vector3& phi) {
  // Jr = I − b [φ]× + c [φ]×², b = (1 − cos θ)/θ², c = (θ − sin θ)/θ³.
  const RotationCoefficients k = ComputeRotationCoefficients(phi.squaredNorm());
  const Matrix3 hat = Hat(phi);
  return Matrix3::Identity() - k.b * hat + k.c * hat * hat;
}

Matrix3 SO3::RightJacobianInverse(const Vector3& phi) {
  // Jr⁻¹ = I + ½ [φ]× + d [φ]×², d = 1/θ² − (1 + cos θ)/(2θ sin θ).
  const double d = InverseCoefficient(phi.squaredNorm());
  const Matrix3 hat = Hat(phi);
  return Matrix3::Identity() + 0.5 * hat + d * hat * hat;
}

Matrix3 SO3::Hat(const Vector3& phi) {
  Matrix3 m;
  m << 0.0, -phi.z(), phi.y(),  //
      phi.z(), 0.0, -phi.x(),   //
      -phi.y(), phi.x(), 0.0;
  return m;
}

Vector3 SO3::Vee(const Matrix3& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

}  // namespace sigmad
