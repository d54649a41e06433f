// Small graphs with known structure for solver tests.
#pragma once

#include <random>

#include "sigmad/graph/factor_graph.h"
#include "sigmad/graph/values.h"

namespace sigmad::testing {

struct Problem {
  FactorGraph graph;
  Values truth;
  Values initial;
};

// A noisy square loop of `n` poses: odometry, one loop closure to pose 0, a
// prior on pose 0; the initial guess perturbs the truth.
inline Problem NoisyLoop(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.05);
  Problem p;
  const DiagonalNoise odom(Eigen::Vector3d(0.1, 0.1, 0.05));
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * 3.14159265358979 * i / n;
    p.truth.Insert(i, SE2(10 * std::cos(a), 10 * std::sin(a), a + 1.5708));
  }
  auto noisy = [&](const SE2& z) {
    return z.Retract({noise(rng), noise(rng), noise(rng)});
  };
  p.graph.Add(Factor::Prior(0, p.truth.At(0),
                            DiagonalNoise(Eigen::Vector3d(0.01, 0.01, 0.01))));
  for (int i = 1; i < n; ++i) {
    p.graph.Add(Factor::Odom(
        i - 1, i, noisy(p.truth.At(i - 1).Between(p.truth.At(i))), odom));
  }
  p.graph.Add(Factor::Between(
      n - 1, 0, noisy(p.truth.At(n - 1).Between(p.truth.At(0))), odom));
  for (int i = 0; i < n; ++i) {
    p.initial.Insert(i, p.truth.At(i).Retract(
                            {5 * noise(rng), 5 * noise(rng), 2 * noise(rng)}));
  }
  return p;
}

// A chain with full-pose GPS on every pose and position-only GPS on some.
inline Problem GpsChain(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  Problem p;
  const Eigen::Vector3d so(0.1, 0.1, 0.05), sg(1.0, 1.0, 0.1);
  SE2 x(0, 0, 0);
  for (int i = 0; i < n; ++i) {
    p.truth.Insert(i, x);
    x = x * SE2(1.0, 0.0, 0.1 * noise(rng));
  }
  auto sample = [&](const Eigen::Vector3d& s) {
    return Vector3(s.x() * noise(rng), s.y() * noise(rng), s.z() * noise(rng));
  };
  for (int i = 0; i < n; ++i) {
    if (i > 0) {
      p.graph.Add(Factor::Odom(
          i - 1, i,
          p.truth.At(i - 1).Between(p.truth.At(i)).Retract(sample(so)),
          DiagonalNoise(so)));
    }
    const SE2 z = p.truth.At(i).Retract(sample(sg));
    p.graph.Add(Factor::Gps(i, z, DiagonalNoise(sg)));
    if (i % 3 == 0) {
      p.graph.Add(Factor::GpsXy(i, z.translation(),
                                DiagonalNoise(Eigen::Vector2d(2.0, 2.0))));
    }
    p.initial.Insert(i, z);
  }
  return p;
}

}  // namespace sigmad::testing
