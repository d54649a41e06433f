// Pieces shared by the dataset generators (nav2d.cpp, nav3d.cpp, city.cpp).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "sigmad/data/random.h"
#include "sigmad/lie/matrix_aliases.h"

namespace sigmad {

// "traj-000", "traj-001", ...: the name of generated trajectory k.
std::string GeneratedTrajectoryName(int k);

// Empty when there is at least one trajectory of at least one step, else
// what to change.
std::string CheckRunSizes(int trajectories, int steps);

// The names of `presets` (each with a `name`), in order.
template <typename Presets>
std::vector<std::string> PresetNamesOf(const Presets& presets) {
  std::vector<std::string> names;
  for (const auto& p : presets) names.emplace_back(p.name);
  return names;
}

// The same joined by ", ".
template <typename Presets>
std::string JoinPresetNames(const Presets& presets) {
  std::string names;
  for (const auto& p : presets) {
    if (!names.empty()) names += ", ";
    names += p.name;
  }
  return names;
}

// Empty when all sigmas are finite and > 0, else
// "<field>[i] must be finite and > 0, got v".
std::string CheckSigmas(const char* field,
                        const Eigen::Ref<const Eigen::VectorXd>& sigmas);

// (σx nx, σy ny, σθ nθ) with n ~ N(0, 1) drawn in the order x, y, θ.
Eigen::Vector3d ScaledNormal(Rng& rng, const Eigen::Vector3d& sigmas);
// The same for six components, drawn in their order.
Vector6 ScaledNormal(Rng& rng, const Vector6& sigmas);

// Gamma(shape, 1) for shape ≥ 1 (Marsaglia and Tsang), and Student-t with
// `dof` > 2 degrees of freedom scaled to unit variance (the heavy-tailed
// gps of nav2d.h and nav3d.h).
double Gamma(Rng& rng, double shape);
double UnitStudentT(Rng& rng, double dof);

// The gps noise of one trajectory, n = σ ∘ u, with u of unit variance per
// component: independent normals by default (exactly ScaledNormal's draws),
// unit Student-t draws when dof > 0, and AR(1) in time, u₀ = ε₀, uₜ = ρ
// uₜ₋₁ + √(1−ρ²) εₜ, when ρ > 0. N components, drawn in their order.
template <int N>
class GpsNoise {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;
  GpsNoise(const Vector& sigmas, double rho, double dof)
      : sigmas_(sigmas),
        rho_(rho),
        innovation_(std::sqrt(1.0 - rho * rho)),
        dof_(dof) {}

  Vector Next(Rng& rng) {
    if (rho_ == 0.0 && dof_ == 0.0) return ScaledNormal(rng, sigmas_);
    Vector epsilon;
    for (int i = 0; i < N; ++i) epsilon[i] = Draw(rng);
    if (rho_ == 0.0) return sigmas_.cwiseProduct(epsilon);
    state_ = started_ ? Vector(rho_ * state_ + innovation_ * epsilon) : epsilon;
    started_ = true;
    return sigmas_.cwiseProduct(state_);
  }

 private:
  double Draw(Rng& rng) const {
    return dof_ == 0.0 ? rng.Normal() : UnitStudentT(rng, dof_);
  }

  Vector sigmas_;
  double rho_;
  double innovation_;  // √(1−ρ²)
  double dof_;
  Vector state_ = Vector::Zero();
  bool started_ = false;
};

}  // namespace sigmad
