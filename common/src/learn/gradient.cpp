#include "sigmad/learn/gradient.h"

#include <cmath>

#include "learn/ift_gradient.h"
#include "sigmad/error.h"
#include "sigmad/learn/sharded_for.h"

namespace sigmad {

const char* GradientMethodName(GradientMethod method) {
  switch (method) {
    case GradientMethod::kFd:
      return "fd";
    case GradientMethod::kFdCentral:
      return "fd-central";
    case GradientMethod::kIft:
      return "ift";
  }
  return "unknown";
}

std::optional<GradientMethod> ParseGradientMethod(const std::string& name) {
  for (GradientMethod m : {GradientMethod::kFd, GradientMethod::kFdCentral,
                           GradientMethod::kIft}) {
    if (name == GradientMethodName(m)) return m;
  }
  return std::nullopt;
}

std::string GradientOptions::Validate() const {
  if (!(relative_step > 0.0) || !(relative_step < 0.5)) {
    return "relative_step must be in (0, 0.5)";
  }
  if (polish_iterations < 0) return "polish_iterations must be >= 0";
  return {};
}

namespace {

void Finish(const LearningProblem& problem, const Eigen::VectorXd& theta,
            const std::vector<TrajectoryOutcome>& base,
            const std::vector<Eigen::MatrixXd>& S, bool want_jacobian,
            GradientResult* result) {
  const double n = static_cast<double>(base.size());
  const int m = problem.parameters.size();
  result->gradient = Eigen::VectorXd::Zero(m);
  if (want_jacobian) {
    result->jtj = Eigen::MatrixXd::Zero(m, m);
    result->jtr = Eigen::VectorXd::Zero(m);
  }
  double sum = 0.0;
  TrajectoryErrorsMean smoothed, online;
  for (std::size_t j = 0; j < base.size(); ++j) {
    sum += base[j].residual.squaredNorm();
    smoothed.Add(base[j].smoothed);
    online.Add(base[j].online);
    if (!S.empty()) {
      const Eigen::VectorXd str = S[j].transpose() * base[j].residual;
      result->gradient += str / n;
      if (want_jacobian) {
        result->jtj.noalias() += S[j].transpose() * S[j] / n;
        result->jtr += str / n;
      }
    }
  }
  result->loss =
      sum / (2.0 * n) + problem.Regularization(theta, &result->gradient);
  result->smoothed = smoothed.Mean();
  result->online = online.Mean();
}

GradientResult FiniteDifferences(const LearningProblem& problem,
                                 const Eigen::VectorXd& theta,
                                 const GradientOptions& options,
                                 ThreadPool& pool,
                                 LearningWorkspace& workspace) {
  const bool central = options.method == GradientMethod::kFdCentral;
  const int m = problem.parameters.size();
  const std::size_t n = problem.trajectories.size();
  // Perturbations: 0 is θ itself, then +τₖ (and −τₖ for central).
  const int perturbations = central ? 2 * m + 1 : m + 1;
  Eigen::VectorXd tau(m);
  for (int k = 0; k < m; ++k) {
    tau[k] = problem.parameters.Step(k, theta[k], options.relative_step);
  }
  std::vector<TrajectoryOutcome> runs(n * perturbations);
  ShardedTasks tasks;
  tasks.per = perturbations;
  tasks.run = [&](std::size_t j, int p, int worker) {
    Eigen::VectorXd perturbed = theta;
    if (p > 0) {
      const int k = (p - 1) % m;
      perturbed[k] += p <= m ? tau[k] : -tau[k];
    }
    runs[j * perturbations + p] = ReplayWithModel(
        problem, perturbed, j, worker, workspace, options.polish_iterations);
  };
  tasks.pack = [&](std::size_t j, RecordWriter& out) {
    for (int p = 0; p < perturbations; ++p) {
      WriteOutcome(runs[j * perturbations + p], out);
    }
  };
  tasks.unpack = [&](std::size_t j, RecordReader& in) {
    for (int p = 0; p < perturbations; ++p) {
      runs[j * perturbations + p] = ReadOutcome(in);
    }
  };
  ShardedFor(problem.exchange, problem.trajectories, pool, tasks);
  std::vector<TrajectoryOutcome> base(n);
  std::vector<Eigen::MatrixXd> S(n);
  for (std::size_t j = 0; j < n; ++j) {
    const TrajectoryOutcome* row = &runs[j * perturbations];
    base[j] = row[0];
    S[j].resize(row[0].residual.size(), m);
    for (int k = 0; k < m; ++k) {
      S[j].col(k) = central ? (row[1 + k].residual - row[1 + m + k].residual) /
                                  (2.0 * tau[k])
                            : (row[1 + k].residual - row[0].residual) / tau[k];
    }
  }
  GradientResult result;
  Finish(problem, theta, base, S, options.want_jacobian, &result);
  result.replays = static_cast<int>(runs.size());
  return result;
}

GradientResult ImplicitFunction(const LearningProblem& problem,
                                const Eigen::VectorXd& theta,
                                const GradientOptions& options,
                                ThreadPool& pool,
                                LearningWorkspace& workspace) {
  if (problem.loss != LossMode::kSmoothed) {
    throw InvalidArgumentError(
        "the ift gradient needs the smoothed loss (each online estimate is "
        "the optimum of a different graph): use fd for loss online");
  }
  const std::size_t n = problem.trajectories.size();
  const ObservationModel model = problem.parameters.ToModel(theta);
  std::vector<TrajectoryOutcome> base(n);
  std::vector<Eigen::MatrixXd> S(options.want_jacobian ? n : 0);
  std::vector<Eigen::VectorXd> str(n);
  ShardedTasks tasks;
  tasks.run = [&](std::size_t j, int, int worker) {
    base[j] = ReplayWithModel(problem, theta, j, worker, workspace,
                              options.polish_iterations);
    const Values estimate = workspace.smoother(worker).Estimate();
    IftSensitivity sensitivity(problem.trajectories[j], model,
                               problem.parameters, estimate,
                               problem.residual_weights);
    if (options.want_jacobian) {
      S[j] = sensitivity.Jacobian();
    } else {
      str[j] = sensitivity.AdjointGradient();
    }
  };
  tasks.pack = [&](std::size_t j, RecordWriter& out) {
    WriteOutcome(base[j], out);
    if (options.want_jacobian) {
      out.Matrix(S[j]);
    } else {
      out.Vector(str[j]);
    }
  };
  tasks.unpack = [&](std::size_t j, RecordReader& in) {
    base[j] = ReadOutcome(in);
    if (options.want_jacobian) {
      S[j] = in.Matrix();
    } else {
      str[j] = in.Vector();
    }
  };
  ShardedFor(problem.exchange, problem.trajectories, pool, tasks);
  GradientResult result;
  Finish(problem, theta, base, S, options.want_jacobian, &result);
  if (!options.want_jacobian) {
    for (std::size_t j = 0; j < n; ++j) {
      result.gradient += str[j] / static_cast<double>(n);
    }
  }
  result.replays = static_cast<int>(n);
  return result;
}

}  // namespace

GradientResult ComputeGradient(const LearningProblem& problem,
                               const Eigen::VectorXd& theta,
                               const GradientOptions& options, ThreadPool& pool,
                               LearningWorkspace& workspace) {
  if (std::string problem_text = options.Validate(); !problem_text.empty()) {
    throw InvalidArgumentError("gradient options: " + problem_text);
  }
  problem.Check();
  if (theta.size() != problem.parameters.size()) {
    throw InvalidArgumentError("theta has the wrong size");
  }
  switch (options.method) {
    case GradientMethod::kFd:
    case GradientMethod::kFdCentral:
      return FiniteDifferences(problem, theta, options, pool, workspace);
    case GradientMethod::kIft:
      return ImplicitFunction(problem, theta, options, pool, workspace);
  }
  throw InvalidArgumentError("unknown gradient method");
}

}  // namespace sigmad
