#include "sigmad/learn/leo.h"

#include "sigmad/data/random.h"
#include "sigmad/error.h"
#include "sigmad/graph/factor_linearization.h"
#include "sigmad/learn/sharded_for.h"

namespace sigmad {
namespace {

// Σᵢ eᵢd(x)² per learned sigma k, over one trajectory's factors, each
// evaluated with the base model's corrections.
Eigen::VectorXd SquaredErrors(const Trajectory& t, const Values& x,
                              const ModelParameters& parameters) {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(parameters.size());
  for (Factor f : t.factors()) {
    bool learned = false;
    for (int k = 0; k < parameters.size(); ++k) {
      learned = learned || parameters.TypeOf(k) == f.type;
    }
    if (!learned) continue;
    parameters.base().Apply(f);
    // By key: a sample's slots need not be its keys.
    const Vector6 e = FactorErrorAt(f, x);
    for (int k = 0; k < parameters.size(); ++k) {
      if (parameters.TypeOf(k) != f.type) continue;
      const double ed = e[parameters.ComponentOf(k)];
      sum[k] += ed * ed;
    }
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
  if (!parameters.SigmasOnly()) {
    throw InvalidArgumentError("LEO learns precisions: give it sigmas only");
  }
  const std::size_t n = problem.trajectories.size();
  std::vector<Eigen::VectorXd> difference(n);
  std::vector<TrajectoryOutcome> outcomes(n);
  ShardedTasks tasks;
  tasks.run = [&](std::size_t j, int, int worker) {
    const Trajectory& t = problem.trajectories[j];
    outcomes[j] = ReplayWithModel(problem, sigma, j, worker, workspace);
    const Eigen::VectorXd gt =
        SquaredErrors(t, t.GroundTruthValues(), parameters);
    Eigen::VectorXd sampled = Eigen::VectorXd::Zero(parameters.size());
    Rng rng = Rng::ForStream(options.seed, j, 7);
    for (int s = 0; s < options.samples; ++s) {
      const Values x = workspace.smoother(worker).SamplePosterior(rng);
      sampled += SquaredErrors(t, x, parameters);
    }
    difference[j] = 0.5 * (gt - sampled / options.samples);
  };
  tasks.pack = [&](std::size_t j, RecordWriter& out) {
    WriteOutcome(outcomes[j], out);
    out.Vector(difference[j]);
  };
  tasks.unpack = [&](std::size_t j, RecordReader& in) {
    outcomes[j] = ReadOutcome(in);
    difference[j] = in.Vector();
  };
  ShardedFor(problem.exchange, problem.trajectories, pool, tasks);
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
