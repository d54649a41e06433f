// Time of one training iteration in the paper's setting (5 d1 trajectories
// of 100 steps, 6 parameters): the gradient by fd, fd-central and ift, on 1
// and 2 threads; and the ift gradient of a feature model (nav2d h1) as the
// factors (steps) and the weights (0, 3, 6, 9 beside the 6 sigmas) grow,
// which should cost by the factors alone. Prints figures; asserts nothing.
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

// h1 data, 5 trajectories of `steps` poses.
Dataset FeatureTraining(int steps) {
  Nav2dOptions o = Nav2dOptions::Preset("h1");
  o.trajectories = 5;
  o.steps = steps;
  o.seed = 1;
  return GenerateNav2d(o);
}

void BM_IftFeatureGradient(benchmark::State& state) {
  const int steps = static_cast<int>(state.range(0));
  const int features = static_cast<int>(state.range(1));
  const Dataset d = FeatureTraining(steps);
  std::vector<std::string> learn = {"odom.sigma", "gps.sigma"};
  const char* more[] = {"odom.sigma@dist", "odom.sigma@turn",
                        "gps.sigma@quality"};
  for (int i = 0; i < features; ++i) learn.push_back(more[i]);
  const LearningProblem problem(d.trajectories,
                                ModelParameters(learn, d.generating_model));
  ThreadPool pool(1);
  LearningWorkspace workspace(problem.smoother, pool.workers());
  GradientOptions options;
  options.method = GradientMethod::kIft;
  const Eigen::VectorXd theta = problem.parameters.ToVector(d.generating_model);
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        ComputeGradient(problem, theta, options, pool, workspace).loss);
  }
  state.SetLabel(std::to_string(5 * (2 * steps - 1)) + " factors, " +
                 std::to_string(problem.parameters.size()) + " entries");
}
BENCHMARK(BM_IftFeatureGradient)
    ->ArgsProduct({{100, 200, 400}, {0, 1, 2, 3}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace sigmad

BENCHMARK_MAIN();
