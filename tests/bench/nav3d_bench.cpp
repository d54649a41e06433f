// The smoother on SE(3) poses as a drone's estimator runs it: a nav3d d1
// trajectory (odom3 every step, gps3 every fifth pose) of T poses replayed
// through iSAM2 one pose per update with the generating sigmas (the
// learner's own replay, timed per update: the update and the newest pose's
// estimate). Issue 26 asks for it flat in T; prints mean / p50 / p99 per
// update, the total and the final error ½Σ‖e‖²_Σ; asserts nothing.
//   build/bin/nav3d_bench [--steps T ...] [--runs N]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "sigmad/data/nav3d.h"
#include "sigmad/solve/trajectory_replay.h"

namespace sigmad {
namespace {

double Percentile(std::vector<double> v, double q) {
  const auto k = static_cast<std::size_t>(q * (v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

void Run(int steps, int runs) {
  Nav3dOptions options = Nav3dOptions::Preset("d1");
  options.steps = steps;
  options.seed = 1;
  const Dataset d = GenerateNav3d(options);
  const Trajectory& t = d.trajectories[0];
  std::vector<double> means, p50s, p99s, totals;
  double error = 0.0;
  for (int r = 0; r < runs; ++r) {
    Isam2 smoother;
    ReplayResult replay;
    ReplayTrajectory(t, &d.generating_model, &smoother, &replay,
                     {.record_online = true,
                      .record_update_times = true,
                      .after_update = {}});
    double total = 0.0;
    for (double s : replay.update_s) total += s;
    totals.push_back(total);
    means.push_back(1e6 * total / static_cast<double>(steps));
    p50s.push_back(1e6 * Percentile(replay.update_s, 0.5));
    p99s.push_back(1e6 * Percentile(replay.update_s, 0.99));
    error = smoother.Error();
  }
  std::printf(
      "nav3d d1 T=%d (%d runs, medians): iSAM2 one pose per update mean "
      "%.1f / p50 %.1f / p99 %.1f us, total %.3f s, final error %.4f\n",
      steps, runs, Percentile(means, 0.5), Percentile(p50s, 0.5),
      Percentile(p99s, 0.5), Percentile(totals, 0.5), error);
}

}  // namespace
}  // namespace sigmad

int main(int argc, char** argv) {
  std::vector<int> steps;
  int runs = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string_view flag = argv[i];
    if (flag == "--steps") {
      steps.push_back(std::atoi(argv[i + 1]));
    } else if (flag == "--runs") {
      runs = std::atoi(argv[i + 1]);
    } else {
      std::fprintf(stderr, "usage: nav3d_bench [--steps T ...] [--runs N]\n");
      return 2;
    }
  }
  if (steps.empty()) steps = {1000, 10000};
  if (runs < 1 ||
      std::any_of(steps.begin(), steps.end(), [](int t) { return t < 1; })) {
    std::fprintf(stderr, "nav3d_bench: --steps and --runs must be >= 1\n");
    return 2;
  }
  for (int t : steps) sigmad::Run(t, runs);
  return 0;
}
