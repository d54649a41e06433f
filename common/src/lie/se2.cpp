#include "sigmad/lie/se2.h"

#include <cmath>

namespace sigmad {
namespace {

// The scalar functions of φ behind V(φ) and Jr(ξ), each with a Taylor series
// below a threshold where the closed form loses precision or divides by 0.
//   a = sin φ / φ            b = (1 - cos φ) / φ
//   c = (φ - sin φ) / φ²     d = (1 - cos φ) / φ²
// 1 - cos φ is computed as 2 sin²(φ/2), which has no cancellation.
struct PhiCoefficients {
  double a, b, c, d;
};

PhiCoefficients Coefficients(double phi) {
  const double phi2 = phi * phi;
  PhiCoefficients k;
  if (std::abs(phi) < 1e-4) {
    k.a = 1.0 - phi2 / 6.0;
    k.b = phi * (0.5 - phi2 / 24.0);
    k.d = 0.5 - phi2 / 24.0;
  } else {
    const double half_sin = std::sin(0.5 * phi);
    const double one_minus_cos = 2.0 * half_sin * half_sin;
    k.a = std::sin(phi) / phi;
    k.b = one_minus_cos / phi;
    k.d = one_minus_cos / phi2;
  }
  if (std::abs(phi) < 1e-2) {
    k.c = phi * (1.0 / 6.0 - phi2 * (1.0 / 120.0 - phi2 / 5040.0));
  } else {
    k.c = (phi - std::sin(phi)) / phi2;
  }
  return k;
}

}  // namespace

SE2 SE2::Exp(const Vector3& xi, Matrix3* J_out_xi) {
  const double phi = xi.z();
  const PhiCoefficients k = Coefficients(phi);
  // t = V(φ) ρ with V = [a -b; b a].
  const Vector2 t(k.a * xi.x() - k.b * xi.y(), k.b * xi.x() + k.a * xi.y());
  if (J_out_xi) *J_out_xi = RightJacobian(xi);
  return SE2(t, SO2(phi));
}

Vector3 SE2::Log(Matrix3* J_out_this) const {
  const double phi = r_.Log();
  // V⁻¹ = [α φ/2; -φ/2 α] with α = (φ/2) cot(φ/2), finite on [-π, π].
  double alpha;
  if (std::abs(phi) < 1e-4) {
    const double phi2 = phi * phi;
    alpha = 1.0 - phi2 / 12.0 - phi2 * phi2 / 720.0;
  } else {
    const double half = 0.5 * phi;
    alpha = half * std::cos(half) / std::sin(half);
  }
  const double h = 0.5 * phi;
  const Vector3 xi(alpha * t_.x() + h * t_.y(), -h * t_.x() + alpha * t_.y(),
                   phi);
  if (J_out_this) *J_out_this = RightJacobianInverse(xi);
  return xi;
}

SE2 SE2::Compose(const SE2& other, Matrix3* J_out_this,
                 Matrix3* J_out_other) const {
  // d(x∘y)/dx = Ad(y⁻¹), d(x∘y)/dy = I.
  if (J_out_this) *J_out_this = other.Inverse().Adjoint();
  if (J_out_other) J_out_other->setIdentity();
  return SE2(t_ + r_.Rotate(other.t_), r_ * other.r_);
}

SE2 SE2::Inverse(Matrix3* J_out_this) const {
  // d(x⁻¹)/dx = -Ad(x).
  if (J_out_this) *J_out_this = -Adjoint();
  const SO2 r_inv = r_.Inverse();
  return SE2(-r_inv.Rotate(t_), r_inv);
}

SE2 SE2::Between(const SE2& other, Matrix3* J_out_this,
                 Matrix3* J_out_other) const {
  const SO2 r_inv = r_.Inverse();
  const SE2 out(r_inv.Rotate(other.t_ - t_), r_inv * other.r_);
  // d(x⁻¹y)/dx = -Ad((x⁻¹y)⁻¹), d(x⁻¹y)/dy = I.
  if (J_out_this) *J_out_this = -out.Inverse().Adjoint();
  if (J_out_other) J_out_other->setIdentity();
  return out;
}

Vector2 SE2::TransformFrom(const Vector2& p, Matrix23* J_out_this,
                           Matrix2* J_out_p) const {
  if (J_out_this) {
    // x ∘ Exp(ξ) · p ≈ R (p + ρ + φ [-p_y, p_x]) + t.
    J_out_this->leftCols<2>() = r_.Matrix();
    J_out_this->col(2) = r_.Rotate(Vector2(-p.y(), p.x()));
  }
  if (J_out_p) *J_out_p = r_.Matrix();
  return r_.Rotate(p) + t_;
}

Matrix3 SE2::Adjoint() const {
  Matrix3 ad;
  ad << r_.c(), -r_.s(), t_.y(),  //
      r_.s(), r_.c(), -t_.x(),    //
      0.0, 0.0, 1.0;
  return ad;
}

Matrix3 SE2::RightJacobian(const Vector3& xi) {
  const PhiCoefficients k = Coefficients(xi.z());
  const double r1 = xi.x();
  const double r2 = xi.y();
  Matrix3 j;
  j << k.a, k.b, r1 * k.c - r2 * k.d,  //
      -k.b, k.a, r1 * k.d + r2 * k.c,  //
      0.0, 0.0, 1.0;
  return j;
}

Matrix3 SE2::RightJacobianInverse(const Vector3& xi) {
  // Jr = [A v; 0 1] with A = [a b; -b a], so Jr⁻¹ = [A⁻¹ -A⁻¹v; 0 1] and
  // A⁻¹ = [a -b; b a] / (a² + b²).
  const PhiCoefficients k = Coefficients(xi.z());
  const double r1 = xi.x();
  const double r2 = xi.y();
  const double det = k.a * k.a + k.b * k.b;
  Matrix2 a_inv;
  a_inv << k.a, -k.b, k.b, k.a;
  a_inv /= det;
  const Vector2 v(r1 * k.c - r2 * k.d, r1 * k.d + r2 * k.c);
  Matrix3 j = Matrix3::Identity();
  j.topLeftCorner<2, 2>() = a_inv;
  j.topRightCorner<2, 1>() = -a_inv * v;
  return j;
}

}  // namespace sigmad
