// The scalar functions of the rotation angle θ = |φ| behind SO(3)'s and
// SE(3)'s Exp, Log, V(φ) and right Jacobians (Solà et al. 2018, §B-C of the
// appendix), shared by so3.cpp and se3.cpp. Each switches to its Taylor
// series below kSeriesAngle, where the closed form divides by a power of θ and
// loses digits to cancellation; each series is kept until its first omitted
// term is below 1e-17 there (θ⁸ ≤ 1e-16 times a coefficient ≤ 1/24).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace sigmad::lie_internal {

inline constexpr double kSeriesAngle = 1e-2;

// The half-angle terms of Exp(φ) and the coefficients of Jr(φ) (eq. 143):
//   Exp(φ) = (cos(θ/2), sin(θ/2)/θ · φ) as a quaternion,
//   Jr(φ) = I − b [φ]× + c [φ]×²,  V(φ) = Jl(φ) = I + b [φ]× + c [φ]×².
struct RotationCoefficients {
  double cos_half;             // cos(θ/2)
  double sin_half_over_theta;  // sin(θ/2) / θ
  double b;                    // (1 − cos θ) / θ²
  double c;                    // (θ − sin θ) / θ³
};

inline RotationCoefficients ComputeRotationCoefficients(double theta2) {
  RotationCoefficients k;
  if (theta2 < kSeriesAngle * kSeriesAngle) {
    const double t2 = theta2;
    k.cos_half = 1.0 - t2 / 8.0 * (1.0 - t2 / 48.0 * (1.0 - t2 / 120.0));
    k.sin_half_over_theta = 0.5 - t2 / 48.0 * (1.0 - t2 / 80.0);
    k.b = 0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0));
    k.c = 1.0 / 6.0 - t2 / 120.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0));
    return k;
  }
  const double theta = std::sqrt(theta2);
  const double s = std::sin(0.5 * theta);
  const double co = std::cos(0.5 * theta);
  k.cos_half = co;
  k.sin_half_over_theta = s / theta;
  // 1 − cos θ = 2 sin²(θ/2) and sin θ = 2 sin(θ/2) cos(θ/2): no cancellation
  // in b, one fewer call to sin.
  k.b = 2.0 * s * s / theta2;
  k.c = (theta - 2.0 * s * co) / (theta2 * theta);
  return k;
}

// The coefficient of [φ]×² in Jr⁻¹(φ) and in V⁻¹(φ) (eq. 144):
//   d = 1/θ² − (1 + cos θ) / (2θ sin θ) = 1/θ² − cot(θ/2) / (2θ),
// finite on [0, 2π) and 1/π² at a half turn. Given cos(θ/2) and sin(θ/2) (or
// any common multiple of both: the quaternion's w and |v|), no trigonometry.
inline double InverseCoefficient(double theta2, double cos_half,
                                 double sin_half) {
  if (theta2 < kSeriesAngle * kSeriesAngle) {
    const double t2 = theta2;
    return 1.0 / 12.0 + t2 / 720.0 * (1.0 + t2 / 42.0 * (1.0 + t2 / 40.0));
  }
  const double theta = std::sqrt(theta2);
  return 1.0 / theta2 - cos_half / (2.0 * theta * sin_half);
}

inline double InverseCoefficient(double theta2) {
  const double half = 0.5 * std::sqrt(theta2);
  return InverseCoefficient(theta2, std::cos(half), std::sin(half));
}

// Log of a quaternion q = (w, v) on its w ≥ 0 hemisphere: φ = θ v/|v| with
// θ = 2 atan2(|v|, w) ∈ [0, π], well conditioned at both ends. The ratio θ/|v|
// is taken on the stored (w, v), so a norm slightly off 1 does not move φ.
// Also returns θ² and the hemisphere's (w, |v|) ∝ (cos(θ/2), sin(θ/2)) for
// InverseCoefficient.
struct QuaternionLog {
  Eigen::Vector3d phi;
  double theta2;
  double w;       // ∝ cos(θ/2), ≥ 0
  double norm_v;  // ∝ sin(θ/2)
};

inline QuaternionLog LogOfQuaternion(const Eigen::Quaterniond& q) {
  // Below this |v|, atan(|v|/w)/|v| by its series: w ≥ 1/√2 there, so the
  // first omitted term, (|v|/w)⁴/5, is below 1e-16 relative.
  constexpr double kSeriesNorm = 1e-4;
  QuaternionLog out;
  const double sign = q.w() < 0.0 ? -1.0 : 1.0;
  out.w = sign * q.w();
  const Eigen::Vector3d v = sign * q.vec();
  out.norm_v = v.norm();
  double theta_over_n;
  if (out.norm_v < kSeriesNorm) {
    const double w = out.w;
    theta_over_n = 2.0 / w * (1.0 - out.norm_v * out.norm_v / (3.0 * w * w));
  } else {
    theta_over_n = 2.0 * std::atan2(out.norm_v, out.w) / out.norm_v;
  }
  out.phi = theta_over_n * v;
  out.theta2 = out.phi.squaredNorm();
  return out;
}

}  // namespace sigmad::lie_internal
