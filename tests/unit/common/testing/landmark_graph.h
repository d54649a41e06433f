// A small planar SLAM problem with variables of two kinds (DESIGN.md §3a):
// SE(2) poses on a circle and 2D landmarks as unknowns, odometry, a prior
// on the first pose and bearing_range from every pose to the landmarks it
// sees (within 12 m). Poses are keys 0..n-1, landmarks kLandmarkKey0 + l.
#pragma once

#include <cmath>
#include <numbers>
#include <random>

#include "sigmad/graph/factor_graph.h"
#include "sigmad/graph/values.h"
#include "small_graphs.h"

namespace sigmad::testing {

inline constexpr Key kLandmarkKey0 = 1000;

// `noise` scales the measurement noise (0: exact measurements, so that the
// optimum is the truth); the initial guess perturbs the truth either way.
// With `landmarks_first` the landmarks take the first slots.
inline Problem LandmarkProblem(int poses, int landmarks, double noise,
                               unsigned seed, bool landmarks_first = false) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Problem p;
  std::vector<SE2> truth;
  for (int i = 0; i < poses; ++i) {
    const double a = 2.0 * std::numbers::pi * i / poses;
    truth.emplace_back(10 * std::cos(a), 10 * std::sin(a), a + 1.5708);
  }
  std::vector<Vector2> marks;
  for (int l = 0; l < landmarks; ++l) {
    const double a = 2.0 * std::numbers::pi * (l + 0.5) / landmarks;
    const double r = l % 2 == 0 ? 6.0 : 14.0;
    marks.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  auto insert_landmarks = [&](Values& v, double jitter) {
    for (int l = 0; l < landmarks; ++l) {
      v.InsertPoint(
          kLandmarkKey0 + static_cast<Key>(l),
          Vector2(marks[l] + jitter * Vector2(normal(rng), normal(rng))));
    }
  };
  if (landmarks_first) {
    insert_landmarks(p.truth, 0.0);
    insert_landmarks(p.initial, 0.5);
  }
  for (int i = 0; i < poses; ++i) {
    p.truth.Insert(i, truth[i]);
    p.initial.Insert(i, truth[i].Retract({0.3 * normal(rng), 0.3 * normal(rng),
                                          0.05 * normal(rng)}));
  }
  if (!landmarks_first) {
    insert_landmarks(p.truth, 0.0);
    insert_landmarks(p.initial, 0.5);
  }
  const DiagonalNoise odom(Eigen::Vector3d(0.1, 0.1, 0.02));
  const DiagonalNoise seen(Eigen::Vector2d(0.02, 0.1));
  p.graph.Add(Factor::Prior(0, truth[0],
                            DiagonalNoise(Eigen::Vector3d(0.01, 0.01, 0.001))));
  for (int i = 0; i + 1 < poses; ++i) {
    const SE2 z =
        truth[i]
            .Between(truth[i + 1])
            .Retract({noise * 0.1 * normal(rng), noise * 0.1 * normal(rng),
                      noise * 0.02 * normal(rng)});
    p.graph.Add(Factor::Odom(i, i + 1, z, odom));
  }
  for (int i = 0; i < poses; ++i) {
    for (int l = 0; l < landmarks; ++l) {
      const Vector2 d = truth[i].rotation().Matrix().transpose() *
                        (marks[l] - truth[i].translation());
      if (d.norm() > 12.0) continue;
      p.graph.Add(Factor::BearingRange(
          i, kLandmarkKey0 + static_cast<Key>(l),
          std::atan2(d.y(), d.x()) + noise * 0.02 * normal(rng),
          d.norm() + noise * 0.1 * normal(rng), seen));
    }
  }
  return p;
}

}  // namespace sigmad::testing
