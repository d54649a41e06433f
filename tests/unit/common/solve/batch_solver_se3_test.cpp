// The batch solver on SE(3) poses: sphere2500 (data/sphere2500, TORO 3D),
// from the chained odometry and with GTSAM's default relative tolerance
// (1e-5), gets at least as low as GTSAM 4.3's Levenberg-Marquardt in the
// same chart (issue 26's table: 1136.69), and its objective is
// PoseGraph3Cost's, the error GTSAM computes.
#include <gtest/gtest.h>

#include "../testing/data_dir.h"
#include "sigmad/data/pose_graph3_cost.h"
#include "sigmad/data/pose_graph3_factors.h"
#include "sigmad/data/pose_graph3_io.h"
#include "sigmad/solve/batch_solver.h"

namespace sigmad {
namespace {

Poses3 PosesOf(const Values& values) {
  Poses3 out;
  for (std::size_t s = 0; s < values.size(); ++s) {
    out.emplace(values.keys()[s], values.pose3_at_slot(s));
  }
  return out;
}

TEST(BatchSolverSe3, Sphere2500ReachesGtsamsMinimum) {
  const PoseGraph3 file =
      ReadPoseGraph3(testing::DataFile("sphere2500/sphere2500.txt"));
  Pose3Factors problem = ToFactors(file);
  ASSERT_EQ(problem.initial.size(), 2500u);
  ASSERT_EQ(problem.graph.size(), 4949u);
  // Anchor the gauge at the first pose's guess; the minimum does not
  // depend on it.
  problem.graph.Add(Factor::Prior3(problem.initial.keys().front(),
                                   problem.initial.pose3_at_slot(0),
                                   DiagonalNoise::Isotropic(6, 1e-4)));
  Values values = problem.initial;
  BatchSolverOptions options;
  options.relative_error_tol = 1e-5;
  const BatchSolverSummary s = SolveBatch(problem.graph, &values, options);
  EXPECT_TRUE(s.converged()) << s.Report();
  const double start = PoseGraph3Cost(file, InitialPoses3(file));
  EXPECT_NEAR(s.initial_error, start, 1e-9 * start);
  const double minimum = PoseGraph3Cost(file, PosesOf(values));
  EXPECT_NEAR(s.final_error, minimum, 1e-6 * minimum) << s.Report();
  EXPECT_LE(minimum, 1136.69) << s.Report();
  EXPECT_GT(minimum, 1100.0) << s.Report();
}

}  // namespace
}  // namespace sigmad
