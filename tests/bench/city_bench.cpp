// Update time of the incremental smoother on city pose graphs (Manhattan
// world, loop closures on revisits, loop probability 0.5) against their
// size. Each iteration replays the whole run, one pose per update; the
// counters are over every update of every iteration. Prints figures;
// asserts nothing.
//   build/bin/city_bench --benchmark_counters_tabular=true
//
// BM_Isam2UpdateCity keeps the default city (10 x 10 blocks of 10 m, 2200 m
// of street), so a longer run passes each place more often and the graph
// gets denser (20000 poses: each street metre ~9 times).
// BM_Isam2UpdateCityScaled grows the city with the run instead
// (blocks ≈ 10 √(poses / 1000)), keeping about 2.2 m of street per pose.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "sigmad/data/city.h"
#include "sigmad/solve/trajectory_replay.h"

namespace sigmad {
namespace {

const Trajectory& CityTrajectory(int steps, int blocks) {
  static std::map<std::pair<int, int>, Dataset> cache;
  auto it = cache.find({steps, blocks});
  if (it == cache.end()) {
    CityOptions options;
    options.steps = steps;
    options.blocks = blocks;
    options.seed = 5;
    it = cache.emplace(std::pair{steps, blocks}, GenerateCity(options)).first;
  }
  return it->second.trajectories[0];
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(q * (v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// Counters (seconds, shown with SI prefixes: u = µs, m = ms): update_mean,
// update_p50, update_p99 and update_max per update; loops, the number of
// loop closures in the run; blocks, the city's size.
void ReplayCity(benchmark::State& state, int blocks) {
  const Trajectory& trajectory =
      CityTrajectory(static_cast<int>(state.range(0)), blocks);
  Isam2 isam;
  ReplayResult result;
  ReplayOptions options;
  options.record_online = false;
  options.record_update_times = true;
  std::vector<double> update_s;
  for (auto _ : state) {
    ReplayTrajectory(trajectory, nullptr, &isam, &result, options);
    benchmark::DoNotOptimize(result.smoothed.data());
    update_s.insert(update_s.end(), result.update_s.begin(),
                    result.update_s.end());
  }
  double total = 0.0;
  for (double s : update_s) total += s;
  const double n = std::max<double>(1.0, static_cast<double>(update_s.size()));
  state.counters["update_mean"] = total / n;
  state.counters["update_p50"] = Percentile(update_s, 0.5);
  state.counters["update_p99"] = Percentile(update_s, 0.99);
  state.counters["update_max"] =
      update_s.empty() ? 0.0
                       : *std::max_element(update_s.begin(), update_s.end());
  std::size_t loops = 0;
  for (const Factor& f : trajectory.factors()) {
    loops += f.type == FactorType::kBetween;
  }
  state.counters["loops"] = static_cast<double>(loops);
  state.counters["blocks"] = blocks;
}

void BM_Isam2UpdateCity(benchmark::State& state) {
  ReplayCity(state, CityOptions().blocks);
}
BENCHMARK(BM_Isam2UpdateCity)
    ->Arg(1000)
    ->Arg(5000)
    ->Arg(20000)
    ->Unit(benchmark::kMillisecond);

void BM_Isam2UpdateCityScaled(benchmark::State& state) {
  const double poses = static_cast<double>(state.range(0));
  ReplayCity(state,
             static_cast<int>(std::lround(10 * std::sqrt(poses / 1000))));
}
BENCHMARK(BM_Isam2UpdateCityScaled)
    ->Arg(1000)
    ->Arg(5000)
    ->Arg(20000)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sigmad

BENCHMARK_MAIN();
