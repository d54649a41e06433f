// The batch solver on the public pose graphs reaches the reference minima of
// shared/data/README.md (independent LM with the exact SE(2) chart).
#include <gtest/gtest.h>

#include "../testing/data_dir.h"
#include "sigmad/data/pose_graph_io.h"
#include "sigmad/solve/batch_solver.h"

namespace sigmad {
namespace {

struct Reference {
  const char* file;
  double minimum;
};

void PrintTo(const Reference& r, std::ostream* os) { *os << r.file; }

class BatchSolverReference : public ::testing::TestWithParam<Reference> {};

TEST_P(BatchSolverReference, ReachesTheMinimumFromTheFilesVertices) {
  const std::string path = testing::DataFile(GetParam().file);
  PoseGraph pg = ReadPoseGraph(path);
  // Anchor the gauge; the minimum does not depend on it.
  const Key first = pg.initial.keys().front();
  pg.graph.Add(Factor::Prior(first, pg.initial.At(first),
                             DiagonalNoise::Isotropic(3, 1e-4)));
  for (auto method : {BatchSolverOptions::Method::kLevenbergMarquardt,
                      BatchSolverOptions::Method::kGaussNewton}) {
    Values values = pg.initial;
    BatchSolverOptions options;
    options.method = method;
    const BatchSolverSummary s = SolveBatch(pg.graph, &values, options);
    EXPECT_TRUE(s.converged()) << s.Report();
    EXPECT_NEAR(s.final_error, GetParam().minimum, 1e-6 * GetParam().minimum)
        << s.Report();
  }
}

INSTANTIATE_TEST_SUITE_P(
    SharedData, BatchSolverReference,
    ::testing::Values(Reference{"noisyToyGraph.txt", 0.0683428242},
                      Reference{"pose2example.txt", 0.5494864475},
                      Reference{"w100.graph", 0.5689273821}),
    [](const auto& info) {
      std::string name = info.param.file;
      return name.substr(0, name.find('.'));
    });

}  // namespace
}  // namespace sigmad
