// Random poses for property tests, from a fixed seed, including angles near
// 0 and ±π where the closed forms switch to series.
#pragma once

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "sigmad/lie/se2.h"

namespace sigmad::testing {

inline std::vector<double> EdgeAngles() {
  constexpr double kPi = std::numbers::pi;
  return {0.0,         1e-12,      -1e-9,       1e-5, -3e-4,
          5e-3,        -2e-2,      0.5,         -1.3, kPi - 1e-9,
          -kPi + 1e-9, kPi - 1e-4, -kPi + 1e-3, 3.0,  -3.1};
}

inline std::vector<SE2> RandomPoses(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(-20.0, 20.0);
  std::uniform_real_distribution<double> ang(-std::numbers::pi,
                                             std::numbers::pi);
  std::vector<SE2> poses;
  for (double a : EdgeAngles()) poses.emplace_back(pos(rng), pos(rng), a);
  for (int i = 0; i < n; ++i) poses.emplace_back(pos(rng), pos(rng), ang(rng));
  return poses;
}

inline std::vector<Vector3> RandomTangents(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(-5.0, 5.0);
  std::uniform_real_distribution<double> ang(-3.1, 3.1);
  std::vector<Vector3> xis;
  for (double a : EdgeAngles()) {
    if (std::abs(a) < 3.1) xis.emplace_back(pos(rng), pos(rng), a);
  }
  for (int i = 0; i < n; ++i) xis.emplace_back(pos(rng), pos(rng), ang(rng));
  return xis;
}

}  // namespace sigmad::testing
