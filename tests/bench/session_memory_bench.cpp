// A full-history session's bytes per pose through its arrays' growth: one
// d1 session (odometry + gps on every pose, the daemon's Session, executor
// inline) streamed one pose per update, memory_bytes measured after every
// pose. A stream's length is not known in advance, so the figure at one
// length says little: this prints it at the lengths either side of each
// growth step, then the least, median and largest bytes per pose over
// every length from 1000 poses on, and the median update time. Prints
// figures; asserts nothing.
//   build/bin/session_memory_bench [poses (5000)]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "session_registry.h"
#include "sigmad/data/nav2d.h"

namespace sigmad {
namespace {

SessionUpdateParams StepRequest(const Trajectory& traj, std::size_t t) {
  SessionUpdateParams input;
  input.poses.push_back({t, std::nullopt, traj.ground_truth[t], std::nullopt});
  for (const Factor& f : traj.StepFactors(t)) {
    input.factors.push_back({f, true});
  }
  return input;
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

void Run(std::size_t poses) {
  Nav2dOptions options = Nav2dOptions::Preset("d1");
  options.steps = static_cast<int>(poses);
  options.seed = 1;
  const Dataset data = GenerateNav2d(options);
  const Trajectory& traj = data.trajectories[0];
  SessionCreateParams params;
  params.model = data.generating_model;
  server::Session session("s-1", params, server::SessionQueue::Inline());

  std::vector<double> per_pose;  // from 1000 poses on
  std::vector<double> update_us;
  double largest = 0.0;
  std::size_t largest_at = 0;
  std::printf("%8s %12s %10s\n", "poses", "memory_B", "B_per_pose");
  std::size_t previous = session.MeasureMemory();
  for (std::size_t t = 0; t < traj.num_steps(); ++t) {
    const SessionUpdateParams request = StepRequest(traj, t);
    const auto start = std::chrono::steady_clock::now();
    session.Apply(request);
    update_us.push_back(std::chrono::duration<double, std::micro>(
                            std::chrono::steady_clock::now() - start)
                            .count());
    const std::size_t n = t + 1;
    const std::size_t bytes = session.MeasureMemory();
    const double b = static_cast<double>(bytes) / static_cast<double>(n);
    if (n >= 1000) {
      per_pose.push_back(b);
      if (b > largest) largest = b, largest_at = n;
    }
    // The lengths either side of a growth step, and every 1000th.
    const bool grew = bytes > previous + previous / 16;
    if (n % 1000 == 0 || (grew && n >= 500)) {
      if (grew && n > 1) {
        std::printf("%8zu %12zu %10.1f\n", n - 1, previous,
                    static_cast<double>(previous) / static_cast<double>(n - 1));
      }
      std::printf("%8zu %12zu %10.1f%s\n", n, bytes, b, grew ? "  grew" : "");
    }
    previous = bytes;
  }
  std::printf(
      "bytes per pose over %zu to %zu poses: least %.1f, median %.1f, "
      "largest %.1f (at %zu poses); an empty session %zu bytes; update "
      "median %.2f us, largest %.0f us\n",
      std::size_t{1000}, poses,
      *std::min_element(per_pose.begin(), per_pose.end()), Median(per_pose),
      largest, largest_at,
      server::Session("s-2", params, server::SessionQueue::Inline())
          .MeasureMemory(),
      Median(update_us), *std::max_element(update_us.begin(), update_us.end()));
}

}  // namespace
}  // namespace sigmad

int main(int argc, char** argv) {
  const std::size_t poses =
      argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 5000;
  if (poses < 1000) {
    std::fprintf(stderr, "usage: session_memory_bench [poses >= 1000]\n");
    return 2;
  }
  sigmad::Run(poses);
  return 0;
}
