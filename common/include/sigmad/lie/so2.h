// SO(2), planar rotations, stored as the unit complex number (cos φ, sin φ).
// Tangent space is R (the angle); SO(2) is abelian, so every Jacobian of
// compose, between and Exp/Log is ±1 and none is exposed.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace sigmad {

class SO2 {
 public:
  SO2() = default;
  explicit SO2(double angle) : c_(std::cos(angle)), s_(std::sin(angle)) {}
  // From a possibly unnormalized (cos, sin) pair; (0, 0) is rejected by
  // callers, it has no direction.
  static SO2 FromCosSin(double c, double s) {
    const double n = std::hypot(c, s);
    return SO2(c / n, s / n, 0);
  }

  static SO2 Exp(double angle) { return SO2(angle); }
  // The angle in [-π, π].
  double Log() const { return std::atan2(s_, c_); }
  double angle() const { return Log(); }
  double c() const { return c_; }
  double s() const { return s_; }

  SO2 Compose(const SO2& other) const {
    return SO2(c_ * other.c_ - s_ * other.s_, s_ * other.c_ + c_ * other.s_, 0);
  }
  SO2 operator*(const SO2& other) const { return Compose(other); }
  SO2 Inverse() const { return SO2(c_, -s_, 0); }
  // this⁻¹ ∘ other.
  SO2 Between(const SO2& other) const { return Inverse().Compose(other); }

  Eigen::Matrix2d Matrix() const {
    Eigen::Matrix2d r;
    r << c_, -s_, s_, c_;
    return r;
  }
  Eigen::Vector2d Rotate(const Eigen::Vector2d& p) const {
    return {c_ * p.x() - s_ * p.y(), s_ * p.x() + c_ * p.y()};
  }
  Eigen::Vector2d Unrotate(const Eigen::Vector2d& p) const {
    return {c_ * p.x() + s_ * p.y(), -s_ * p.x() + c_ * p.y()};
  }

 private:
  SO2(double c, double s, int /*raw*/) : c_(c), s_(s) {}
  double c_ = 1.0;
  double s_ = 0.0;
};

// Wraps an angle to [-π, π).
double WrapAngle(double angle);

}  // namespace sigmad
