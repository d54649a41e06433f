// The smoother on SE(3) poses against issue 26's GTSAM row: sphere2500
// (TORO 3D, 2,500 poses, 4,949 edges) replayed through iSAM2 one pose per
// update — the pose, its guess x̂ₜ₋₁ ∘ zₜ₋₁,ₜ, every edge whose newest pose it
// is; timed: the update and the newest pose's estimate — and solved batch
// by Levenberg-Marquardt from the chained odometry. Errors are
// PoseGraph3Cost's, ½Σ‖Log(z⁻¹ ∘ xᵢ⁻¹ ∘ xⱼ)‖²_Ω, the chart GTSAM's figures
// are in. Prints figures; asserts nothing.
//   build/bin/sphere2500_bench [--data FILE] [--runs N] [--batch 0|1]
//                              [--trace FILE]
// (--batch 0 skips the batch solves; --trace writes one line per update:
// t, variables re-eliminated, relinearized, batch, microseconds.)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "sigmad/data/pose_graph3_cost.h"
#include "sigmad/data/pose_graph3_factors.h"
#include "sigmad/data/pose_graph3_io.h"
#include "sigmad/solve/batch_solver.h"
#include "sigmad/solve/isam2.h"

namespace sigmad {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

double Percentile(std::vector<double> v, double q) {
  const auto k = static_cast<std::size_t>(q * (v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

struct Replay {
  std::vector<double> update_s;  // per pose
  double final_error = 0.0;
};

// The factors by the pose they arrive with (their newest key), in file order.
std::vector<std::vector<Factor>> ByNewestPose(const Pose3Factors& problem) {
  std::vector<std::vector<Factor>> out(problem.initial.size());
  for (const Factor& f : problem.graph) {
    out[problem.initial.Slot(f.NewestKey())].push_back(f);
  }
  return out;
}

Replay ReplayIsam2(const PoseGraph3& file, const Pose3Factors& problem,
                   std::FILE* trace) {
  const std::vector<std::vector<Factor>> steps = ByNewestPose(problem);
  Isam2 isam;
  Replay out;
  SE3 previous;
  for (std::size_t t = 0; t < steps.size(); ++t) {
    const Key key = problem.initial.keys()[t];
    std::vector<Factor> step = steps[t];
    Values guess;
    if (t == 0) {
      guess.Insert(key, problem.initial.pose3_at_slot(0));
      step.push_back(Factor::Prior3(key, problem.initial.pose3_at_slot(0),
                                    DiagonalNoise::Isotropic(6, 1e-4)));
    } else {
      // x̂ₜ₋₁ ∘ z of the odometry edge from the previous pose.
      const auto odom = std::find_if(step.begin(), step.end(), [&](auto& f) {
        return f.type == FactorType::kOdom3 && f.keys[0] + 1 == key;
      });
      guess.Insert(key, odom == step.end() ? problem.initial.pose3_at_slot(t)
                                           : previous * odom->pose3_z());
    }
    const auto start = Clock::now();
    const Isam2UpdateResult result = isam.Update(step, guess);
    previous = isam.EstimatePose3(key);
    out.update_s.push_back(Seconds(start, Clock::now()));
    if (trace != nullptr) {
      double fill = 0.0;
      const BayesTree& tree = isam.bayes_tree();
      for (std::uint32_t s = 0; s <= t; ++s) {
        const double m = static_cast<double>(tree.clique(s).separator_dim());
        fill += m * m;
      }
      std::fprintf(trace, "%zu %d %d %d %.0f %.0f\n", t,
                   result.variables_reeliminated, result.variables_relinearized,
                   result.batch ? 1 : 0, 1e6 * out.update_s.back(), fill);
    }
  }
  Poses3 poses;
  const Values estimate = isam.Estimate();
  for (std::size_t s = 0; s < estimate.size(); ++s) {
    poses.emplace(estimate.keys()[s], estimate.pose3_at_slot(s));
  }
  out.final_error = PoseGraph3Cost(file, poses);
  return out;
}

void PrintBatch(const PoseGraph3& file, Pose3Factors problem,
                double relative_error_tol) {
  problem.graph.Add(Factor::Prior3(problem.initial.keys().front(),
                                   problem.initial.pose3_at_slot(0),
                                   DiagonalNoise::Isotropic(6, 1e-4)));
  Values values = problem.initial;
  BatchSolverOptions options;
  options.relative_error_tol = relative_error_tol;
  const BatchSolverSummary s = SolveBatch(problem.graph, &values, options);
  Poses3 poses;
  for (std::size_t k = 0; k < values.size(); ++k) {
    poses.emplace(values.keys()[k], values.pose3_at_slot(k));
  }
  std::printf(
      "batch LM from the chained odometry, relative tolerance %g: %d "
      "iterations (%d linear solves), %.2f s, error %.2f -> %.2f\n",
      relative_error_tol, s.iterations, s.linear_solves, s.solve_s,
      s.initial_error, PoseGraph3Cost(file, poses));
}

int Main(int argc, char** argv) {
  std::string path = SIGMAD_SOURCE_DATA_DIR "/sphere2500/sphere2500.txt";
  int runs = 3;
  bool batch = true;
  std::string trace_path;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string_view flag = argv[i];
    if (flag == "--data") {
      path = argv[i + 1];
    } else if (flag == "--runs") {
      runs = std::max(1, std::atoi(argv[i + 1]));
    } else if (flag == "--batch") {
      batch = std::atoi(argv[i + 1]) != 0;
    } else if (flag == "--trace") {
      trace_path = argv[i + 1];
    } else {
      std::fprintf(
          stderr,
          "usage: sphere2500_bench [--data FILE] [--runs N] [--batch 0|1] "
          "[--trace FILE]\n");
      return 2;
    }
  }
  const PoseGraph3 file = ReadPoseGraph3(path);
  const Pose3Factors problem = ToFactors(file);
  std::printf("%s: %zu poses, %zu edges\n", path.c_str(),
              problem.initial.size(), problem.graph.size());
  std::vector<double> means;
  for (int r = 0; r < runs; ++r) {
    std::FILE* trace =
        trace_path.empty() ? nullptr : std::fopen(trace_path.c_str(), "w");
    const Replay replay = ReplayIsam2(file, problem, trace);
    if (trace != nullptr) std::fclose(trace);
    double total = 0.0;
    for (double s : replay.update_s) total += s;
    const double mean = total / static_cast<double>(replay.update_s.size());
    means.push_back(mean);
    std::printf(
        "iSAM2 run %d, one pose per update: mean / p50 / p99 %.0f / %.0f / "
        "%.0f us, total %.2f s, final error %.2f\n",
        r + 1, 1e6 * mean, 1e6 * Percentile(replay.update_s, 0.5),
        1e6 * Percentile(replay.update_s, 0.99), total, replay.final_error);
  }
  std::printf("iSAM2 mean update, median of %d runs: %.0f us\n", runs,
              1e6 * Percentile(means, 0.5));
  if (batch) {
    PrintBatch(file, problem, 1e-5);  // GTSAM's default
    PrintBatch(file, problem, BatchSolverOptions().relative_error_tol);
  }
  return 0;
}

}  // namespace
}  // namespace sigmad

int main(int argc, char** argv) { return sigmad::Main(argc, argv); }
