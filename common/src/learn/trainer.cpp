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

// The trust region of each entry's step per LM iteration (in the
// optimizer's coordinates): a factor e for a positive entry in log space
// (half its value when clamping), 1 unit for a bias, and for a feature
// weight the step that moves log q (or β) by 1 at the feature's RMS over
// the training factors, so that a weight on range (tens of metres) steps
// as cautiously as one on a one-hot.
Eigen::VectorXd TrustRegion(const ModelParameters& parameters,
                            std::span<const Trajectory> train) {
  Eigen::VectorXd limit = Eigen::VectorXd::Ones(parameters.size());
  for (int k = 0; k < parameters.size(); ++k) {
    if (!parameters.IsWeight(k)) continue;
    double sum = 0.0, n = 0.0;
    for (const Trajectory& t : train) {
      for (const Factor& f : t.factors()) {
        if (f.type != parameters.TypeOf(k)) continue;
        const double v = parameters.entry(k).feature->Evaluate(f);
        sum += v * v;
        n += 1.0;
      }
    }
    if (sum > 0.0) limit[k] = 1.0 / std::sqrt(sum / n);
  }
  return limit;
}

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
    : Trainer(options, pool, local_) {}

Trainer::Trainer(const TrainerOptions& options, ThreadPool& pool,
                 TrajectoryExchange& exchange)
    : options_(options), pool_(pool), exchange_(exchange) {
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
  const ModelParameters parameters =
      ModelParameters::ForLearning(options_.learn, train, initial);
  LearningProblem problem{train, parameters};
  problem.loss = options_.loss;
  problem.lambda = options_.lambda;
  problem.smoother = options_.smoother;
  problem.residual_weights = options_.residual_weights;
  problem.exchange = &exchange_;
  if (options_.anchor_weight > 0.0) {
    problem.anchor_weight = options_.anchor_weight;
    problem.anchor =
        parameters.ToVector(MaximumLikelihoodModel(train, parameters));
  }
  problem.Check();
  TrainerSummary summary;
  summary.method = options_.method;
  summary.parameters = parameters;
  Eigen::VectorXd theta = parameters.ToVector(initial);

  auto finish = [&](const std::string& termination) {
    summary.termination = termination;
    summary.learned = parameters.ToModel(theta);
    summary.scale = MaximumLikelihoodScale(train, summary.learned, parameters);
    Eigen::VectorXd rescaled = theta;
    for (int k = 0; k < parameters.size(); ++k) {
      if (parameters.IsSigma(k)) rescaled[k] *= summary.scale;
    }
    summary.rescaled = parameters.ToModel(rescaled);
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
    theta = parameters.ToVector(MaximumLikelihoodModel(train, parameters));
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
  // θ from the optimizer's coordinates and back: log θₖ for the positive
  // entries (kLogSigma), θₖ itself for a bias and when clamping.
  const bool log_space = options_.positivity == Positivity::kLogSigma;
  const auto in_log = [&](int k) {
    return log_space && parameters.Positive(k);
  };
  auto apply_step = [&](const Eigen::VectorXd& step) {
    for (int k = 0; k < parameters.size(); ++k) {
      theta[k] = in_log(k) ? theta[k] * std::exp(step[k]) : theta[k] + step[k];
      if (parameters.Positive(k)) {
        theta[k] = std::max(theta[k], options_.min_sigma);
      }
    }
  };
  // d/d(optimizer coordinate) = d/dθ ⊙ (θ for log θ, 1 for θ).
  auto chain = [&]() -> Eigen::VectorXd {
    Eigen::VectorXd d = Eigen::VectorXd::Ones(theta.size());
    for (int k = 0; k < parameters.size(); ++k) {
      if (in_log(k)) d[k] = theta[k];
    }
    return d;
  };

  if (options_.method == LearnMethod::kLeo) {
    // LEO optimizes the precisions of the sigmas with Adam, decaying its
    // learning rate; the other entries stay at their initial values.
    const ModelParameters sigmas = parameters.Sigmas(parameters.ToModel(theta));
    LearningProblem leo_problem = problem;
    leo_problem.parameters = sigmas;
    leo_problem.anchor_weight = 0.0;
    Eigen::VectorXd sigma = sigmas.ToVector(parameters.ToModel(theta));
    Eigen::VectorXd w = sigma.cwiseAbs2().cwiseInverse();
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
          ComputeLeoGradient(leo_problem, w, leo, pool_, workspace);
      w = (w + adam.Step(g.gradient, lr)).cwiseMax(leo.min_precision);
      lr *= options_.leo_decay;
      const bool go_on = record(g.loss, g.smoothed, t0, theta);
      sigma = w.cwiseInverse().cwiseSqrt();
      theta = parameters.ToVector(sigmas.ToModel(sigma));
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
  // A kernel's threshold is in whitened units, so it breaks the invariance.
  bool scale_invariant = problem.lambda == 0.0 && problem.anchor_weight == 0.0;
  for (const Trajectory& t : train) {
    for (const Factor& f : t.factors()) {
      if (!parameters.Contains(f.type) || initial.Robust(f.type).enabled()) {
        scale_invariant = false;
      }
    }
  }
  double mu = options_.lm_initial_damping;
  const Eigen::VectorXd trust = TrustRegion(parameters, train);
  for (int it = 0; it < options_.iterations; ++it) {
    if (cancelled()) {
      summary.cancelled = true;
      return finish("cancelled");
    }
    const auto t0 = Clock::now();
    GradientResult g;
    try {
      g = ComputeGradient(problem, theta, gradient, pool_, workspace);
    } catch (const IndeterminateSystemError& e) {
      // A perturbation of an accepted θ the smoother cannot solve (sigmas
      // drifted far apart along a direction the loss hardly sees): keep θ.
      return finish(std::string("stopped: ") + e.what());
    }
    const Eigen::VectorXd D = chain();
    Eigen::MatrixXd jtj = g.jtj;
    Eigen::VectorXd jtr = g.jtr;
    problem.Regularization(theta, &jtr, &jtj);
    const Eigen::MatrixXd A = D.asDiagonal() * jtj * D.asDiagonal();
    const Eigen::VectorXd b = D.cwiseProduct(jtr);
    // The flat direction of the loss without λ: every σ scaled alike (1 in
    // log σ, θ itself in σ); the other entries do not move along it.
    Eigen::VectorXd flat = Eigen::VectorXd::Zero(theta.size());
    for (int k = 0; k < parameters.size(); ++k) {
      if (parameters.IsSigma(k)) flat[k] = log_space ? 1.0 : theta[k];
    }
    flat.normalize();
    const Eigen::VectorXd saved = theta;
    bool accepted = false;
    double new_loss = g.loss;
    while (!accepted) {
      Eigen::MatrixXd damped = A;
      damped.diagonal() += mu * A.diagonal().cwiseMax(1e-12);
      Eigen::VectorXd step = damped.ldlt().solve(-b);
      if (scale_invariant) step -= flat * flat.dot(step);
      // A trust region on top of the damping (TrustRegion).
      double shrink = 1.0;
      for (int k = 0; k < parameters.size(); ++k) {
        const double limit = in_log(k)                ? 1.0
                             : parameters.Positive(k) ? 0.5 * theta[k]
                                                      : trust[k];
        if (std::abs(step[k]) > limit) {
          shrink = std::min(shrink, limit / std::abs(step[k]));
        }
      }
      step *= shrink;
      apply_step(step);
      double trial_loss = std::numeric_limits<double>::infinity();
      try {
        // The same smoother as the gradient's (polished alike), so that
        // the two losses compare.
        trial_loss = EvaluateLoss(problem, theta, pool_, workspace,
                                  gradient.polish_iterations)
                         .loss;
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
