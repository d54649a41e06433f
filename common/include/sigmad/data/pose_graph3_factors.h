// A 3D pose graph of the public files (pose_graph3.h) as the engine's
// factors: each edge a relative-pose factor on SE(3) poses, odom3 from pose
// i to pose i + 1 and between3 otherwise (loop closures), its six sigmas
// the inverse square roots of its information matrix's diagonal; the
// initial guess InitialPoses3's.
#pragma once

#include <string>

#include "sigmad/data/pose_graph3.h"
#include "sigmad/graph/factor_graph.h"
#include "sigmad/graph/values.h"

namespace sigmad {

struct Pose3Factors {
  FactorGraph graph;  // one factor per edge, in file order
  Values initial;     // SE(3) poses ascending by key
};

// Throws InvalidArgumentError naming the edge for an information matrix with
// an off-diagonal entry that is not 0 (factors carry diagonal noise, as the
// 2D readers take it; sphere2500's are diagonal) or a diagonal entry that is
// not finite and > 0.
Pose3Factors ToFactors(const PoseGraph3& graph);

}  // namespace sigmad
