// Random rotations, 3D poses and their tangents for property tests, from a
// fixed seed, including the angles where the closed forms switch to series
// (near 0, either side of 1e-2 and 0.1) and angles near a half turn.
#pragma once

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "sigmad/lie/se3.h"
#include "sigmad/lie/so3.h"

namespace sigmad::testing {

// Rotation angles in [0, π): the edges of every branch of so3.cpp and
// se3.cpp, then moderate ones, then a half turn approached to 1e-9.
inline std::vector<double> EdgeRotationAngles() {
  constexpr double kPi = std::numbers::pi;
  return {0.0,    1e-12,  1e-9,       1e-6,       1e-5,      1.9e-4,
          2.1e-4, 9.9e-3, 1.01e-2,    0.099,      0.101,     0.5,
          1.3,    2.5,    kPi - 1e-3, kPi - 1e-6, kPi - 1e-9};
}

class RandomLieSampler {
 public:
  explicit RandomLieSampler(unsigned seed) : rng_(seed) {}

  Vector3 Axis() {
    std::normal_distribution<double> g(0.0, 1.0);
    Vector3 v(g(rng_), g(rng_), g(rng_));
    return v.normalized();
  }
  Vector3 Translation(double half_width) {
    std::uniform_real_distribution<double> u(-half_width, half_width);
    return {u(rng_), u(rng_), u(rng_)};
  }
  double Angle(double max) {
    return std::uniform_real_distribution<double>(0.0, max)(rng_);
  }
  // Uniform on SO(3) (a normalized Gaussian quaternion); about half of them
  // are stored with w < 0.
  SO3 UniformRotation() {
    std::normal_distribution<double> g(0.0, 1.0);
    Eigen::Vector4d q(g(rng_), g(rng_), g(rng_), g(rng_));
    q.normalize();
    return SO3::FromQuaternion(q[0], q[1], q[2], q[3]);
  }

 private:
  std::mt19937 rng_;
};

// Rotation vectors with |φ| < π: each edge angle about a random axis, then
// n with angles uniform in [0, 3.1].
inline std::vector<Vector3> RandomRotationVectors(int n, unsigned seed) {
  RandomLieSampler s(seed);
  std::vector<Vector3> out;
  for (double a : EdgeRotationAngles()) out.push_back(a * s.Axis());
  for (int i = 0; i < n; ++i) out.push_back(s.Angle(3.1) * s.Axis());
  return out;
}

// Rotations: Exp of the edge angles (also exactly π, and the same angles
// reached the other way round, Exp((2π − a) u), stored with w < 0), then n
// uniform ones.
inline std::vector<SO3> RandomRotations(int n, unsigned seed) {
  RandomLieSampler s(seed);
  std::vector<SO3> out;
  for (double a : EdgeRotationAngles()) {
    out.push_back(SO3::Exp(a * s.Axis()));
    out.push_back(SO3::Exp((2.0 * std::numbers::pi - a) * s.Axis()));
  }
  out.push_back(SO3::Exp(std::numbers::pi * s.Axis()));
  for (int i = 0; i < n; ++i) out.push_back(s.UniformRotation());
  return out;
}

// SE(3) tangents (ρ, φ): ρ uniform in [−5, 5]³, φ as RandomRotationVectors.
inline std::vector<Vector6> RandomTangents3(int n, unsigned seed) {
  RandomLieSampler s(seed + 1000);
  std::vector<Vector6> out;
  for (const Vector3& phi : RandomRotationVectors(n, seed)) {
    Vector6 xi;
    xi << s.Translation(5.0), phi;
    out.push_back(xi);
  }
  return out;
}

// SE(3) poses: t uniform in [−20, 20]³, R as RandomRotations.
inline std::vector<SE3> RandomPoses3(int n, unsigned seed) {
  RandomLieSampler s(seed + 1000);
  std::vector<SE3> out;
  for (const SO3& r : RandomRotations(n, seed)) {
    out.emplace_back(s.Translation(20.0), r);
  }
  return out;
}

}  // namespace sigmad::testing
