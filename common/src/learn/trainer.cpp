#include "sigmad/learn/trainer.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "sigmad/error.h"
#include "sigmad/learn/mle.h"

namespace sigmad {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// Adam (Kingma & Ba 2015) on a parameter vector.
class Adam {
 public:
  explicit Adam(Eigen::Index n)
      : m_(Eigen::VectorXd::Zero(n)), v_(Eigen::VectorXd::Zero(n)) {}
  Eigen::VectorXd Step(const Eigen::VectorXd& g, double lr) {
    constexpr double kBeta1 = 0.9, kBeta2 = 0.999, kEps = 1e-8;
    ++t_;
    m_ = kBeta1 * m_ + (1 - kBeta1) * g;
    v_ = kBeta2 * v_ + (1 - kBeta2) * g.cwiseAbs2();
    const double c1 = 1 - std::pow(kBeta1, t_);
    const double c2 = 1 - std::pow(kBeta2, t_);
    return -lr * (m_ / c1).cwiseQuotient(
                     ((v_ / c2).cwiseSqrt().array() + kEps).matrix());
  }

 private:
  Eigen::VectorXd m_, v_;
  int t_ = 0;
};

}  // namespace

const char* LearnMethodName(LearnMethod method) {
  switch (method) {
    case LearnMethod::kFd:
      return "fd";
    case LearnMethod::kFdCentral:
      return "fd-central";
    case LearnMethod::kIft:
      return "ift";
    case LearnMethod::kLeo:
      return "leo";
    case LearnMethod::kMle:
      return "mle";
    case LearnMethod::kOracle:
      return "oracle";
  }
  return "unknown";
}

std::optional<LearnMethod> ParseLearnMethod(const std::string& name) {
  for (LearnMethod m :
       {LearnMethod::kFd, LearnMethod::kFdCentral, LearnMethod::kIft,
        LearnMethod::kLeo, LearnMethod::kMle, LearnMethod::kOracle}) {
    if (name == LearnMethodName(m)) return m;
  }
  return std::nullopt;
}

const char* OptimizerName(Optimizer optimizer) {
  switch (optimizer) {
    case Optimizer::kGradientDescent:
      return "gd";
    case Optimizer::kAdam:
      return "adam";
    case Optimizer::kLevenbergMarquardt:
      return "lm";
  }
  return "unknown";
}

std::optional<Optimizer> ParseOptimizer(const std::string& name) {
  for (Optimizer o : {Optimizer::kGradientDescent, Optimizer::kAdam,
                      Optimizer::kLevenbergMarquardt}) {
    if (name == OptimizerName(o)) return o;
  }
  return std::nullopt;
}

std::string TrainerOptions::Validate() const {
  if (iterations < 0) return "iterations must be >= 0";
  if (!(learning_rate > 0.0)) return "learning rate must be > 0";
  if (!(lambda >= 0.0)) return "lambda must be >= 0";
  if (!(min_sigma > 0.0)) return "min_sigma must be > 0";
  if (!(lm_initial_damping > 0.0)) return "lm_initial_damping must be > 0";
  if (leo.samples < 1) return "leo samples must be >= 1";
  if (std::string g = gradient.Validate(); !g.empty()) return g;
  return smoother.Validate();
}

Trainer::Trainer(const TrainerOptions& options, ThreadPool& pool)
    : options_(options), pool_(pool) {
  if (std::string problem = options.Validate(); !problem.empty()) {
    throw InvalidArgumentError("trainer options: " + problem);
  }
}

TrainerSummary Trainer::Train(std::span<const Trajectory> train,
                              const ObservationModel& initial,
                              const ObservationModel* oracle,
                              const ProgressCallback& progress,
                              const std::atomic<bool>* cancel) {
  const auto start = Clock::now();
  const ModelParameters parameters = ModelParameters::ForTrajectories(train);
  LearningProblem problem{train, parameters};
  problem.loss = options_.loss;
  problem.lambda = options_.lambda;
  problem.smoother = options_.smoother;
  problem.residual_weights = options_.residual_weights;
  if (options_.anchor_weight > 0.0) {
    problem.anchor_weight = options_.anchor_weight;
    problem.anchor =
        parameters.ToVector(MaximumLikelihoodSigmas(train, parameters));
  }
  problem.Check();
  TrainerSummary summary;
  summary.method = options_.method;
  Eigen::VectorXd theta = parameters.ToVector(initial);

  auto finish = [&](const std::string& termination) {
    summary.termination = termination;
    summary.learned = parameters.ToModel(theta);
    summary.scale = MaximumLikelihoodScale(train, summary.learned, parameters);
    summary.rescaled = parameters.ToModel(theta * summary.scale);
    summary.iterations = static_cast<int>(summary.history.size());
    std::vector<double> times;
    for (const IterationRecord& r : summary.history) {
      times.push_back(r.iteration_s);
    }
    if (!times.empty()) {
      std::nth_element(times.begin(), times.begin() + times.size() / 2,
                       times.end());
      summary.median_iteration_s = times[times.size() / 2];
    }
    summary.total_s = Seconds(start);
    return summary;
  };

  if (options_.method == LearnMethod::kMle) {
    theta = parameters.ToVector(MaximumLikelihoodSigmas(train, parameters));
    return finish("closed form");
  }
  if (options_.method == LearnMethod::kOracle) {
    if (!oracle) throw InvalidArgumentError("oracle needs the true model");
    theta = parameters.ToVector(*oracle);
    return finish("given");
  }

  LearningWorkspace workspace(options_.smoother, pool_.workers());
  // Records an iteration started at θ = `at`; false when training must stop.
  auto record = [&](double loss, const TrajectoryErrors& errors,
                    Clock::time_point iteration_start,
                    const Eigen::VectorXd& at) {
    IterationRecord r;
    r.iteration = static_cast<int>(summary.history.size());
    r.loss = loss;
    r.train = errors;
    r.theta = at;
    r.elapsed_s = Seconds(start);
    r.iteration_s = Seconds(iteration_start);
    summary.history.push_back(r);
    if (progress && !progress(r)) return false;
    return true;
  };
  auto cancelled = [&] {
    return cancel && cancel->load(std::memory_order_relaxed);
  };
  // θ from the optimizer's coordinates and back.
  const bool log_space = options_.positivity == Positivity::kLogSigma;
  auto apply_step = [&](const Eigen::VectorXd& step) {
    if (log_space) {
      theta = (theta.array().log() + step.array()).exp().matrix();
    } else {
      theta = (theta + step).cwiseMax(options_.min_sigma);
    }
    theta = theta.cwiseMax(options_.min_sigma);
  };
  // d/d(optimizer coordinate) = d/dθ ⊙ (σ for log σ, 1 for θ).
  auto chain = [&]() -> Eigen::VectorXd {
    return log_space ? theta : Eigen::VectorXd::Ones(theta.size());
  };

  if (options_.method == LearnMethod::kLeo) {
    // LEO optimizes precisions with Adam, decaying its learning rate.
    Eigen::VectorXd w = theta.cwiseAbs2().cwiseInverse();
    Adam adam(w.size());
    double lr = options_.leo_learning_rate;
    for (int it = 0; it < options_.iterations; ++it) {
      if (cancelled()) {
        summary.cancelled = true;
        return finish("cancelled");
      }
      const auto t0 = Clock::now();
      LeoOptions leo = options_.leo;
      leo.seed = options_.leo.seed + static_cast<std::uint64_t>(it);
      const LeoGradient g =
          ComputeLeoGradient(problem, w, leo, pool_, workspace);
      w = (w + adam.Step(g.gradient, lr)).cwiseMax(leo.min_precision);
      lr *= options_.leo_decay;
      const bool go_on = record(g.loss, g.smoothed, t0, theta);
      theta = w.cwiseInverse().cwiseSqrt();
      if (!go_on) return finish("stopped");
    }
    return finish("iterations");
  }

  GradientOptions gradient = options_.gradient;
  gradient.method = options_.method == LearnMethod::kIft ? GradientMethod::kIft
                    : options_.method == LearnMethod::kFdCentral
                        ? GradientMethod::kFdCentral
                        : GradientMethod::kFd;

  if (options_.optimizer != Optimizer::kLevenbergMarquardt) {
    Adam adam(theta.size());
    for (int it = 0; it < options_.iterations; ++it) {
      if (cancelled()) {
        summary.cancelled = true;
        return finish("cancelled");
      }
      const auto t0 = Clock::now();
      const GradientResult g =
          ComputeGradient(problem, theta, gradient, pool_, workspace);
      const Eigen::VectorXd grad = g.gradient.cwiseProduct(chain());
      const Eigen::VectorXd step =
          options_.optimizer == Optimizer::kAdam
              ? adam.Step(grad, options_.learning_rate)
              : Eigen::VectorXd(-options_.learning_rate * grad);
      if (!record(g.loss, g.smoothed, t0, theta)) return finish("stopped");
      apply_step(step);
      if (step.lpNorm<Eigen::Infinity>() < options_.step_tolerance) {
        return finish("converged");
      }
    }
    return finish("iterations");
  }

  // Levenberg-Marquardt on 0.5‖R‖² + λ‖θ‖².
  gradient.want_jacobian = true;
  // Without regularization and with every factor's sigmas learned, scaling
  // all sigmas alike changes nothing: keep off that direction.
  bool scale_invariant = problem.lambda == 0.0 && problem.anchor_weight == 0.0;
  for (const Trajectory& t : train) {
    for (const Factor& f : t.factors()) {
      if (!parameters.Contains(f.type)) scale_invariant = false;
    }
  }
  double mu = options_.lm_initial_damping;
  for (int it = 0; it < options_.iterations; ++it) {
    if (cancelled()) {
      summary.cancelled = true;
      return finish("cancelled");
    }
    const auto t0 = Clock::now();
    const GradientResult g =
        ComputeGradient(problem, theta, gradient, pool_, workspace);
    const Eigen::VectorXd D = chain();
    Eigen::MatrixXd jtj = g.jtj;
    Eigen::VectorXd jtr = g.jtr;
    problem.Regularization(theta, &jtr, &jtj);
    const Eigen::MatrixXd A = D.asDiagonal() * jtj * D.asDiagonal();
    const Eigen::VectorXd b = D.cwiseProduct(jtr);
    // The flat direction of the loss without λ: every σ scaled alike (1 in
    // log σ, θ itself in σ).
    Eigen::VectorXd flat =
        log_space ? Eigen::VectorXd::Ones(theta.size()) : theta;
    flat.normalize();
    const Eigen::VectorXd saved = theta;
    bool accepted = false;
    double new_loss = g.loss;
    while (!accepted) {
      Eigen::MatrixXd damped = A;
      damped.diagonal() += mu * A.diagonal().cwiseMax(1e-12);
      Eigen::VectorXd step = damped.ldlt().solve(-b);
      if (scale_invariant) step -= flat * flat.dot(step);
      // A trust region on top of the damping: at most a factor e per σ (or
      // half of σ when clamping) per iteration.
      const double limit = log_space ? 1.0 : 0.5 * theta.minCoeff();
      const double largest = step.lpNorm<Eigen::Infinity>();
      if (largest > limit) step *= limit / largest;
      apply_step(step);
      double trial_loss = std::numeric_limits<double>::infinity();
      try {
        trial_loss = EvaluateLoss(problem, theta, pool_, workspace).loss;
      } catch (const IndeterminateSystemError&) {
        // Sigmas so uneven that the smoother cannot solve: reject the step.
      }
      if (trial_loss < g.loss) {
        accepted = true;
        new_loss = trial_loss;
        mu = std::max(mu / 10.0, 1e-12);
      } else {
        theta = saved;
        mu *= 10.0;
        if (mu > 1e8) break;
      }
    }
    if (!record(g.loss, g.smoothed, t0, saved)) return finish("stopped");
    if (!accepted) return finish("no decrease");
    if (g.loss - new_loss <= options_.tolerance * g.loss) {
      return finish("converged");
    }
  }
  return finish("iterations");
}

}  // namespace sigmad
