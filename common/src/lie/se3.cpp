#include "sigmad/lie/se3.h"

#include <cmath>

#include "lie/rotation_coefficients.h"
#include "sigmad/error.h"

namespace sigmad {
namespace {

using lie_internal::ComputeRotationCoefficients;
using lie_internal::InverseCoefficient;
using lie_internal::LogOfQuaternion;
using lie_internal::QuaternionLog;
using lie_internal::RotationCoefficients;

// Below this angle the coefficients of Q take their power series, summed to
// the 8th term (the first omitted one is below 1e-16 relative at θ = 1). The
// closed forms cancel: k1's relative error is about ε/θ², and k1 multiplies
// FP + PF, of size θ|ρ|, so it would cost ε|ρ|/θ absolute, 100 ε|ρ| at 1e-2;
// k2's and k3's cancel to θ⁴ and θ⁵ out of terms of size 1 and θ. At θ ≥ 1
// every closed form is within 200 ε of its value.
constexpr double kQSeriesAngle = 1.0;
constexpr int kQSeriesTerms = 8;

// Σₖ (−1)ᵏ aₖ θ²ᵏ by Horner's rule, a = the series' coefficients.
double AlternatingSeries(const double (&a)[kQSeriesTerms], double theta2) {
  double sum = 0.0;
  for (int k = kQSeriesTerms - 1; k >= 0; --k) {
    sum = (k % 2 == 0 ? a[k] : -a[k]) + theta2 * sum;
  }
  return sum;
}

// The coefficients of the three series, from n! computed at compile time:
//   k1 = Σ (−1)ᵏ θ²ᵏ/(2k+3)!, k2 = Σ (−1)ᵏ θ²ᵏ/(2k+4)!,
//   k3 = Σ (−1)ᵏ (k+1) θ²ᵏ/(2k+5)!.
constexpr double Factorial(int n) {
  return n <= 1 ? 1.0 : n * Factorial(n - 1);
}

struct QSeriesCoefficients {
  double k1[kQSeriesTerms], k2[kQSeriesTerms], k3[kQSeriesTerms];
};

constexpr QSeriesCoefficients MakeQSeriesCoefficients() {
  QSeriesCoefficients q{};
  for (int k = 0; k < kQSeriesTerms; ++k) {
    q.k1[k] = 1.0 / Factorial(2 * k + 3);
    q.k2[k] = 1.0 / Factorial(2 * k + 4);
    q.k3[k] = (k + 1.0) / Factorial(2 * k + 5);
  }
  return q;
}

constexpr QSeriesCoefficients kQSeries = MakeQSeriesCoefficients();

// Q(ρ, φ), the upper-right block of Jl(ρ, φ) (Solà et al. 2018, eq. 180;
// Barfoot and Furgale 2014), with P = [ρ]× and F = [φ]×:
//   Q = ½ P + k1 (FP + PF + FPF) + k2 (FFP + PFF − 3 FPF)
//       + k3 (FPFF + FFPF),
//   k1 = (θ − sin θ)/θ³, k2 = (θ²/2 + cos θ − 1)/θ⁴,
//   k3 = (2θ − 3 sin θ + θ cos θ)/(2θ⁵).
Matrix3 QBlock(const Vector3& rho, const Vector3& phi) {
  const double theta2 = phi.squaredNorm();
  double k1, k2, k3;
  if (theta2 < kQSeriesAngle * kQSeriesAngle) {
    k1 = AlternatingSeries(kQSeries.k1, theta2);
    k2 = AlternatingSeries(kQSeries.k2, theta2);
    k3 = AlternatingSeries(kQSeries.k3, theta2);
  } else {
    const double theta = std::sqrt(theta2);
    const double sin_theta = std::sin(theta);
    const double cos_theta = std::cos(theta);
    k1 = (theta - sin_theta) / (theta2 * theta);
    k2 = (0.5 * theta2 + cos_theta - 1.0) / (theta2 * theta2);
    k3 = (2.0 * theta - 3.0 * sin_theta + theta * cos_theta) /
         (2.0 * theta2 * theta2 * theta);
  }
  const Matrix3 p = SO3::Hat(rho);
  const Matrix3 f = SO3::Hat(phi);
  const Matrix3 fp = f * p;
  const Matrix3 pf = p * f;
  const Matrix3 fpf = fp * f;
  return 0.5 * p + k1 * (fp + pf + fpf) + k2 * (f * fp + pf * f - 3.0 * fpf) +
         k3 * (fpf * f + f * fpf);
}

// [a, b; 0, a]: the shape of SE(3)'s adjoints and right Jacobians.
Matrix6 BlockTriangular(const Matrix3& a, const Matrix3& b) {
  Matrix6 m;
  m.topLeftCorner<3, 3>() = a;
  m.topRightCorner<3, 3>() = b;
  m.bottomLeftCorner<3, 3>().setZero();
  m.bottomRightCorner<3, 3>() = a;
  return m;
}

// Ad(x⁻¹) = [Rᵀ, −Rᵀ [t]×; 0, Rᵀ] of x = (t, R), without forming x⁻¹.
Matrix6 InverseAdjoint(const Vector3& t, const Matrix3& r) {
  const Matrix3 rt = r.transpose();
  return BlockTriangular(rt, -rt * SO3::Hat(t));
}

}  // namespace

SE3 SE3::FromVector(const Vector7& v) {
  if (!v.head<3>().allFinite()) {
    throw InvalidArgumentError("pose translation is not finite");
  }
  return SE3(v.head<3>(), SO3::FromQuaternion(v[3], v[4], v[5], v[6]));
}

Vector7 SE3::Vector() const {
  const Eigen::Quaterniond q = r_.Quaternion();
  Vector7 v;
  v << t_, q.w(), q.x(), q.y(), q.z();
  return v;
}

SE3 SE3::Exp(const Vector6& xi, Matrix6* J_out_xi) {
  const Vector3 rho = xi.head<3>();
  const Vector3 phi = xi.tail<3>();
  const RotationCoefficients k = ComputeRotationCoefficients(phi.squaredNorm());
  // t = V(φ) ρ = ρ + b φ × ρ + c φ × (φ × ρ).
  const Vector3 phi_rho = phi.cross(rho);
  const Vector3 t = rho + k.b * phi_rho + k.c * phi.cross(phi_rho);
  const Vector3 v = k.sin_half_over_theta * phi;
  if (J_out_xi) *J_out_xi = RightJacobian(xi);
  return SE3(t, SO3(Eigen::Quaterniond(k.cos_half, v.x(), v.y(), v.z())));
}

Vector6 SE3::Log(Matrix6* J_out_this) const {
  const QuaternionLog log = LogOfQuaternion(r_.q_);
  const Vector3& phi = log.phi;
  // ρ = V(φ)⁻¹ t = t − ½ φ × t + d φ × (φ × t) (V⁻¹ = Jl⁻¹(φ), eq. 144's
  // transpose), with d from the quaternion's own half-angle terms.
  const double d = InverseCoefficient(log.theta2, log.w, log.norm_v);
  const Vector3 phi_t = phi.cross(t_);
  Vector6 xi;
  xi << t_ - 0.5 * phi_t + d * phi.cross(phi_t), phi;
  if (J_out_this) *J_out_this = RightJacobianInverse(xi);
  return xi;
}

SE3 SE3::Compose(const SE3& other, Matrix6* J_out_this,
                 Matrix6* J_out_other) const {
  // d(x∘y)/dx = Ad(y⁻¹), d(x∘y)/dy = I.
  if (J_out_this) {
    *J_out_this = InverseAdjoint(other.t_, other.r_.Matrix());
  }
  if (J_out_other) J_out_other->setIdentity();
  return SE3(t_ + r_.Rotate(other.t_), r_ * other.r_);
}

SE3 SE3::Inverse(Matrix6* J_out_this) const {
  // d(x⁻¹)/dx = −Ad(x).
  if (J_out_this) *J_out_this = -Adjoint();
  const SO3 r_inv = r_.Inverse();
  return SE3(-r_inv.Rotate(t_), r_inv);
}

SE3 SE3::Between(const SE3& other, Matrix6* J_out_this,
                 Matrix6* J_out_other) const {
  const SO3 r_inv = r_.Inverse();
  const SE3 out(r_inv.Rotate(other.t_ - t_), r_inv * other.r_);
  // d(x⁻¹y)/dx = −Ad((x⁻¹y)⁻¹), d(x⁻¹y)/dy = I.
  if (J_out_this) *J_out_this = -InverseAdjoint(out.t_, out.r_.Matrix());
  if (J_out_other) J_out_other->setIdentity();
  return out;
}

Vector3 SE3::TransformFrom(const Vector3& p, Matrix36* J_out_this,
                           Matrix3* J_out_p) const {
  if (J_out_this || J_out_p) {
    // x ∘ Exp(δ) · p ≈ R (p + ρ + φ × p) + t.
    const Matrix3 r = r_.Matrix();
    if (J_out_this) {
      J_out_this->leftCols<3>() = r;
      J_out_this->rightCols<3>() = -r * SO3::Hat(p);
    }
    if (J_out_p) *J_out_p = r;
  }
  return r_.Rotate(p) + t_;
}

Vector3 SE3::TransformTo(const Vector3& p, Matrix36* J_out_this,
                         Matrix3* J_out_p) const {
  const Vector3 q = r_.Unrotate(p - t_);
  if (J_out_this) {
    // (x ∘ Exp(δ))⁻¹ · p = Exp(−δ) · q ≈ q − ρ − φ × q.
    J_out_this->leftCols<3>() = -Matrix3::Identity();
    J_out_this->rightCols<3>() = SO3::Hat(q);
  }
  if (J_out_p) *J_out_p = r_.Matrix().transpose();
  return q;
}

Matrix6 SE3::Adjoint() const {
  const Matrix3 r = r_.Matrix();
  return BlockTriangular(r, SO3::Hat(t_) * r);
}

Matrix6 SE3::RightJacobian(const Vector6& xi) {
  // Jr(ξ) = Jl(−ξ) (eq. 179-180).
  return BlockTriangular(SO3::RightJacobian(xi.tail<3>()),
                         QBlock(-xi.head<3>(), -xi.tail<3>()));
}

Matrix6 SE3::RightJacobianInverse(const Vector6& xi) {
  // [A Q; 0 A]⁻¹ = [A⁻¹, −A⁻¹ Q A⁻¹; 0, A⁻¹].
  const Matrix3 jr_inv = SO3::RightJacobianInverse(xi.tail<3>());
  return BlockTriangular(
      jr_inv, -jr_inv * QBlock(-xi.head<3>(), -xi.tail<3>()) * jr_inv);
}

}  // namespace sigmad
