#include "sigmad/learn/leo.h"

#include "sigmad/data/random.h"

namespace sigmad {
namespace {

// Σᵢ eᵢd(x)² per learned parameter k, over one trajectory's factors.
Eigen::VectorXd SquaredErrors(const Trajectory& t, const Values& x,
                              const ModelParameters& parameters,
                              const std::array<int, kNumFactorTypes>& offset) {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(parameters.size());
  for (const Factor& f : t.factors()) {
    const int first = offset[static_cast<int>(f.type)];
    if (first < 0) continue;
    const SE2& x0 = x.pose_at_slot(f.keys[0]);
    const Vector3 e = FactorError(
        f, x0, f.arity() == 2 ? &x.pose_at_slot(f.keys[1]) : nullptr);
    for (int d = 0; d < f.dim(); ++d) sum[first + d] += e[d] * e[d];
  }
  return sum;
}

}  // namespace

LeoGradient ComputeLeoGradient(const LearningProblem& problem,
                               const Eigen::VectorXd& precision,
                               const LeoOptions& options, ThreadPool& pool,
                               LearningWorkspace& workspace) {
  problem.Check();
  const Eigen::VectorXd w = precision.cwiseMax(options.min_precision);
  const Eigen::VectorXd sigma = w.cwiseInverse().cwiseSqrt();
  const ModelParameters& parameters = problem.parameters;
  std::array<int, kNumFactorTypes> offset;
  offset.fill(-1);
  for (int k = parameters.size() - 1; k >= 0; --k) {
    offset[static_cast<int>(parameters.TypeOf(k))] = k;
  }
  const std::size_t n = problem.trajectories.size();
  std::vector<Eigen::VectorXd> difference(n);
  std::vector<TrajectoryOutcome> outcomes(n);
  pool.ParallelFor(n, [&](std::size_t j, int worker) {
    const Trajectory& t = problem.trajectories[j];
    outcomes[j] = ReplayWithModel(problem, sigma, j, worker, workspace);
    const Eigen::VectorXd gt =
        SquaredErrors(t, t.GroundTruthValues(), parameters, offset);
    Eigen::VectorXd sampled = Eigen::VectorXd::Zero(parameters.size());
    Rng rng = Rng::ForStream(options.seed, j, 7);
    for (int s = 0; s < options.samples; ++s) {
      const Values x = workspace.smoother(worker).SamplePosterior(rng);
      sampled += SquaredErrors(t, x, parameters, offset);
    }
    difference[j] = 0.5 * (gt - sampled / options.samples);
  });
  LeoGradient result;
  result.gradient = Eigen::VectorXd::Zero(parameters.size());
  TrajectoryErrorsMean smoothed, online;
  for (std::size_t j = 0; j < n; ++j) {
    result.gradient += difference[j] / static_cast<double>(n);
    smoothed.Add(outcomes[j].smoothed);
    online.Add(outcomes[j].online);
  }
  result.loss = w.dot(result.gradient) + options.l2 * w.squaredNorm();
  result.gradient += 2.0 * options.l2 * w;
  result.smoothed = smoothed.Mean();
  result.online = online.Mean();
  return result;
}

}  // namespace sigmad
