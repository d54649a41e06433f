#include "sigmad/data/pose_graph3_factors.h"

#include <cmath>
#include <sstream>

#include "sigmad/error.h"

namespace sigmad {
namespace {

// The edge's sigmas, 1/√Ωₖₖ, in SE3's tangent order.
DiagonalNoise EdgeNoise(const PoseGraph3::Edge& e) {
  const auto fail = [&](const std::string& what) {
    std::ostringstream out;
    out << "edge " << e.i << " -> " << e.j << ": " << what;
    throw InvalidArgumentError(out.str());
  };
  Eigen::VectorXd sigmas(6);
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) {
      if (r != c && e.information(r, c) != 0.0) {
        fail("information entry (" + std::to_string(r) + ", " +
             std::to_string(c) +
             ") is off-diagonal and non-zero; only diagonal noise is "
             "supported");
      }
    }
    const double w = e.information(r, r);
    if (!std::isfinite(w) || w <= 0.0) {
      fail("information entry (" + std::to_string(r) + ", " +
           std::to_string(r) + ") must be finite and > 0");
    }
    sigmas[r] = 1.0 / std::sqrt(w);
  }
  return DiagonalNoise(sigmas);
}

}  // namespace

Pose3Factors ToFactors(const PoseGraph3& graph) {
  Pose3Factors out;
  for (const auto& [key, pose] : InitialPoses3(graph)) {
    out.initial.Insert(key, pose);
  }
  for (const PoseGraph3::Edge& e : graph.edges) {
    const DiagonalNoise noise = EdgeNoise(e);
    out.graph.Add(e.j == e.i + 1 ? Factor::Odom3(e.i, e.j, e.z, noise)
                                 : Factor::Between3(e.i, e.j, e.z, noise));
  }
  return out;
}

}  // namespace sigmad
