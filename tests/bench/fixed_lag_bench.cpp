// Fixed-lag sessions: memory and update time over a long stream, and how
// far the kept window is from a full smoother's. Prints figures; asserts
// nothing.
//   build/bin/fixed_lag_bench [poses (100000)] [lag (500)] [lag-only]
// (lag-only: no full-history session beside it, so that the RSS column is
// the fixed-lag session's and the pre-generated stream's alone)
//
// 1. One d1 session (odometry + gps, the daemon's Session, executor
//    inline) streamed one pose per update, fixed-lag and full-history side
//    by side: every 10,000 poses the process RSS, each session's
//    memory_bytes, and the median, p99 and largest update time of the last
//    10,000 updates.
// 2. The kept window against a full smoother fed the same factors, at the
//    end of a d1 run and of a city run (loop closures; those reaching a
//    pose older than the window cannot enter a fixed-lag smoother and are
//    left out of both): RMSE and largest difference of the kept poses'
//    translations and headings.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "process_memory.h"
#include "session_registry.h"
#include "sigmad/data/city.h"
#include "sigmad/data/nav2d.h"
#include "sigmad/solve/fixed_lag_smoother.h"
#include "sigmad/solve/trajectory_replay.h"

namespace sigmad {
namespace {

using server::Session;

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(q * (v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

SessionUpdateParams StepRequest(const Trajectory& traj, std::size_t t) {
  SessionUpdateParams input;
  input.poses.push_back({t, std::nullopt, traj.ground_truth[t], std::nullopt});
  for (const Factor& f : traj.StepFactors(t)) {
    FactorIn in;
    in.factor = f;
    in.has_sigmas = true;
    input.factors.push_back(in);
  }
  return input;
}

Session MakeSession(const ObservationModel& model, std::size_t lag) {
  SessionCreateParams params;
  params.model = model;
  params.lag.lag = lag;
  return Session("s-1", params, server::SessionQueue::Inline());
}

void LongStream(std::size_t poses, std::size_t lag, bool lag_only) {
  Nav2dOptions options = Nav2dOptions::Preset("d1");
  options.steps = static_cast<int>(poses);
  options.seed = 1;
  const Dataset data = GenerateNav2d(options);
  const Trajectory& traj = data.trajectories[0];
  Session lagged = MakeSession(data.generating_model, lag);
  Session full = MakeSession(data.generating_model, 0);
  std::printf(
      "d1 stream of %zu poses, lag %zu (the stream itself, generated "
      "beforehand, holds %.1f MB)\n",
      poses, lag, traj.num_factors() * sizeof(Factor) / 1e6);
  std::printf("%8s %9s | %12s %9s %9s %9s | %12s %9s %9s %9s\n", "poses",
              "rss_MB", "lag_bytes", "p50_us", "p99_us", "max_us", "full_bytes",
              "p50_us", "p99_us", "max_us");
  std::vector<double> lag_us, full_us;
  for (std::size_t t = 0; t < traj.num_steps(); ++t) {
    const SessionUpdateParams request = StepRequest(traj, t);
    auto start = std::chrono::steady_clock::now();
    lagged.Apply(request);
    auto mid = std::chrono::steady_clock::now();
    if (!lag_only) full.Apply(request);
    auto end = std::chrono::steady_clock::now();
    lag_us.push_back(
        std::chrono::duration<double, std::micro>(mid - start).count());
    full_us.push_back(
        std::chrono::duration<double, std::micro>(end - mid).count());
    if ((t + 1) % 10000 == 0 || t + 1 == traj.num_steps()) {
      std::printf(
          "%8zu %9.1f | %12zu %9.1f %9.1f %9.1f | %12zu %9.1f %9.1f %9.1f\n",
          t + 1, server::ResidentBytes() / 1e6, lagged.MeasureMemory(),
          Percentile(lag_us, 0.5), Percentile(lag_us, 0.99),
          *std::max_element(lag_us.begin(), lag_us.end()), full.MeasureMemory(),
          Percentile(full_us, 0.5), Percentile(full_us, 0.99),
          *std::max_element(full_us.begin(), full_us.end()));
      std::fflush(stdout);
      lag_us.clear();
      full_us.clear();
    }
  }
}

// Feeds `traj` to both, leaving out factors on poses the fixed-lag one
// dropped; prints the kept window's difference.
void CompareWindow(const char* name, const Trajectory& traj, std::size_t lag) {
  FixedLagSmoother lagged({}, {.lag = lag});
  Isam2 full;
  std::size_t left_out = 0;
  for (std::size_t t = 0; t < traj.num_steps(); ++t) {
    std::vector<Factor> step;
    for (const Factor& f : traj.StepFactors(t)) {
      const Key lo =
          f.arity() == 2 ? std::min(f.keys[0], f.keys[1]) : f.keys[0];
      if (lo < lagged.first_kept()) {
        ++left_out;
      } else {
        step.push_back(f);
      }
    }
    Values values;
    std::optional<SE2> previous;
    if (t > 0) previous = lagged.window().Estimate(t - 1);
    values.Insert(t, PredictPose(step, t, previous ? &*previous : nullptr));
    lagged.Update(step, values);
    full.Update(step, values);
  }
  double sum_t = 0.0, max_t = 0.0, sum_r = 0.0, max_r = 0.0;
  const Key first = lagged.first_kept();
  for (Key k = first; k < traj.num_steps(); ++k) {
    const SE2 a = lagged.window().Estimate(k);
    const SE2 b = full.Estimate(k);
    const double dt = (a.translation() - b.translation()).norm();
    const double dr = std::abs(a.LocalCoordinates(b)[2]);
    sum_t += dt * dt;
    sum_r += dr * dr;
    max_t = std::max(max_t, dt);
    max_r = std::max(max_r, dr);
  }
  const double n = static_cast<double>(traj.num_steps() - first);
  std::printf(
      "%-6s %6zu poses, lag %zu: kept %6.0f, factors left out %zu; "
      "difference to the full smoother: translation RMSE %.2e m, max %.2e m; "
      "heading RMSE %.2e rad, max %.2e rad\n",
      name, traj.num_steps(), lag, n, left_out, std::sqrt(sum_t / n), max_t,
      std::sqrt(sum_r / n), max_r);
}

}  // namespace
}  // namespace sigmad

int main(int argc, char** argv) {
  const std::size_t poses =
      argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 100000;
  const std::size_t lag = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 500;
  const bool lag_only = argc > 3 && std::string(argv[3]) == "lag-only";
  sigmad::LongStream(poses, lag, lag_only);
  if (lag_only) return 0;
  sigmad::Nav2dOptions d1 = sigmad::Nav2dOptions::Preset("d1");
  d1.steps = 3000;
  d1.seed = 2;
  sigmad::CompareWindow("d1", sigmad::GenerateNav2d(d1).trajectories[0], lag);
  sigmad::CityOptions city;
  city.steps = 3000;
  city.seed = 5;
  sigmad::CompareWindow("city", sigmad::GenerateCity(city).trajectories[0],
                        lag);
  return 0;
}
