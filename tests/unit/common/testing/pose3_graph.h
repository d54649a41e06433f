// A small 3D problem: SE(3) poses of a drone climbing and turning on a
// helix, with every factor type on SE(3) poses — odom3 between consecutive
// poses, between3 loop closures a turn apart, gps_xyz, altitude, gravity
// and a prior3 on the first pose. Poses are keys 0..n-1.
#pragma once

#include <cmath>
#include <numbers>
#include <random>

#include "sigmad/graph/factor_graph.h"
#include "sigmad/graph/values.h"
#include "small_graphs.h"

namespace sigmad::testing {

// `noise` scales the measurement noise (0: exact measurements, so that the
// optimum is the truth); the initial guess perturbs the truth either way.
inline Problem Pose3Problem(int poses, double noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto jitter = [&](double scale) {
    Vector6 xi;
    for (int i = 0; i < 6; ++i) xi[i] = scale * normal(rng);
    return xi;
  };
  Problem p;
  std::vector<SE3> truth;
  constexpr int kPerTurn = 20;
  for (int i = 0; i < poses; ++i) {
    const double a = 2.0 * std::numbers::pi * i / kPerTurn;
    const SO3 r = SO3::FromRollPitchYaw(0.1 * std::sin(a), 0.05, a + 1.5708);
    truth.emplace_back(Vector3(8 * std::cos(a), 8 * std::sin(a), 0.3 * i), r);
    p.truth.Insert(static_cast<Key>(i), truth.back());
    p.initial.Insert(static_cast<Key>(i),
                     truth.back().Retract(jitter(noise > 0 ? 0.05 : 0.02)));
  }
  Eigen::VectorXd six(6);
  six << 0.05, 0.05, 0.05, 0.01, 0.01, 0.02;
  const DiagonalNoise odom(six);
  p.graph.Add(Factor::Prior3(0, truth[0], DiagonalNoise::Isotropic(6, 1e-3)));
  for (int i = 1; i < poses; ++i) {
    const Key k = static_cast<Key>(i);
    const SE3 z = truth[i - 1].Between(truth[i]);
    Vector6 e = jitter(noise);
    e.array() *= six.array();
    p.graph.Add(Factor::Odom3(k - 1, k, z.Retract(e), odom));
    if (i >= kPerTurn && i % 7 == 0) {
      const SE3 loop = truth[i - kPerTurn].Between(truth[i]);
      p.graph.Add(Factor::Between3(k - kPerTurn, k, loop.Retract(e), odom));
    }
    if (i % 5 == 0) {
      const Vector3 t = truth[i].translation() +
                        noise * 0.5 * Vector3(normal(rng), normal(rng), 0);
      p.graph.Add(Factor::GpsXyz(k, t, DiagonalNoise(Vector3(0.5, 0.5, 1.0))));
    }
    if (i % 3 == 0) {
      p.graph.Add(Factor::Altitude(k, truth[i].z() + noise * 0.2 * normal(rng),
                                   DiagonalNoise::Isotropic(1, 0.2)));
    }
    if (i % 2 == 0) {
      const Vector3 up =
          truth[i].rotation().Matrix().transpose() * Vector3(0, 0, 1) +
          noise * 0.01 * Vector3(normal(rng), normal(rng), 0);
      p.graph.Add(Factor::Gravity(k, up, DiagonalNoise::Isotropic(2, 0.01)));
    }
  }
  return p;
}

}  // namespace sigmad::testing
