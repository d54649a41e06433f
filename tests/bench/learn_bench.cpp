// Time of one training iteration in the paper's setting (5 d1 trajectories
// of 100 steps, 6 parameters): the gradient by fd, fd-central and ift, on 1
// and 2 threads. Prints figures; asserts nothing.
#include <benchmark/benchmark.h>

#include "sigmad/data/nav2d.h"
#include "sigmad/learn/gradient.h"

namespace sigmad {
namespace {

const Dataset& PaperTraining() {
  static const Dataset d = [] {
    Nav2dOptions o = Nav2dOptions::Preset("d1");
    o.trajectories = 5;
    o.steps = 100;
    o.seed = 1;
    return GenerateNav2d(o);
  }();
  return d;
}

void BM_GradientIteration(benchmark::State& state) {
  const auto method = static_cast<GradientMethod>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const Dataset& d = PaperTraining();
  const LearningProblem problem(
      d.trajectories, ModelParameters::ForTrajectories(d.trajectories));
  ThreadPool pool(threads);
  LearningWorkspace workspace(problem.smoother, pool.workers());
  GradientOptions options;
  options.method = method;
  const Eigen::VectorXd theta = Eigen::VectorXd::Ones(6);
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        ComputeGradient(problem, theta, options, pool, workspace).loss);
  }
  state.SetLabel(std::string(GradientMethodName(method)) + ", " +
                 std::to_string(threads) + " threads");
}
BENCHMARK(BM_GradientIteration)
    ->ArgsProduct({{static_cast<int>(GradientMethod::kFd),
                    static_cast<int>(GradientMethod::kFdCentral),
                    static_cast<int>(GradientMethod::kIft)},
                   {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace sigmad

BENCHMARK_MAIN();
