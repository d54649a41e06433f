#include "training_run.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "sigmad/error.h"
#include "sigmad/learn/mle.h"

namespace sigmad::learn_internal {
namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since)
      .count();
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

LearningProblem MakeProblem(const TrainerOptions& options,
                            std::span<const Trajectory> train,
                            const ModelParameters& parameters,
                            TrajectoryExchange& exchange) {
  LearningProblem problem{train, parameters};
  problem.loss = options.loss;
  problem.lambda = options.lambda;
  problem.smoother = options.smoother;
  problem.residual_weights = options.residual_weights;
  problem.exchange = &exchange;
  if (options.anchor_weight > 0.0) {
    problem.anchor_weight = options.anchor_weight;
    problem.anchor =
        parameters.ToVector(MaximumLikelihoodModel(train, parameters));
  }
  problem.Check();
  return problem;
}

}  // namespace

TrainingRun::TrainingRun(const TrainerOptions& options, ThreadPool& pool,
                         TrajectoryExchange& exchange,
                         std::span<const Trajectory> train,
                         const ObservationModel& initial,
                         const ProgressCallback& progress,
                         const std::atomic<bool>* cancel)
    : options_(options),
      pool_(pool),
      train_(train),
      initial_(initial),
      progress_(progress),
      cancel_(cancel),
      start_(Clock::now()),
      parameters_(ModelParameters::ForLearning(options.learn, train, initial)),
      problem_(MakeProblem(options, train, parameters_, exchange)),
      theta_(parameters_.ToVector(initial)),
      workspace_(options.smoother, pool.workers()) {
  summary_.method = options.method;
  summary_.parameters = parameters_;
}

TrainerSummary TrainingRun::Finish(const std::string& termination) {
  summary_.termination = termination;
  summary_.learned = parameters_.ToModel(theta_);
  summary_.scale =
      MaximumLikelihoodScale(train_, summary_.learned, parameters_);
  Eigen::VectorXd rescaled = theta_;
  for (int k = 0; k < parameters_.size(); ++k) {
    if (parameters_.IsSigma(k)) rescaled[k] *= summary_.scale;
  }
  summary_.rescaled = parameters_.ToModel(rescaled);
  summary_.iterations = static_cast<int>(summary_.history.size());
  std::vector<double> times;
  for (const IterationRecord& r : summary_.history) {
    times.push_back(r.iteration_s);
  }
  if (!times.empty()) {
    std::nth_element(times.begin(), times.begin() + times.size() / 2,
                     times.end());
    summary_.median_iteration_s = times[times.size() / 2];
  }
  summary_.total_s = Seconds(start_);
  return summary_;
}

bool TrainingRun::Record(double loss, const TrajectoryErrors& errors,
                         Clock::time_point iteration_start,
                         const Eigen::VectorXd& at) {
  IterationRecord r;
  r.iteration = static_cast<int>(summary_.history.size());
  r.loss = loss;
  r.train = errors;
  r.theta = at;
  r.elapsed_s = Seconds(start_);
  r.iteration_s = Seconds(iteration_start);
  summary_.history.push_back(r);
  return !progress_ || progress_(r);
}

bool TrainingRun::Cancelled() const {
  return cancel_ && cancel_->load(std::memory_order_relaxed);
}

bool TrainingRun::InLog(int k) const {
  return options_.positivity == Positivity::kLogSigma &&
         parameters_.Positive(k);
}

void TrainingRun::ApplyStep(const Eigen::VectorXd& step) {
  for (int k = 0; k < parameters_.size(); ++k) {
    theta_[k] = InLog(k) ? theta_[k] * std::exp(step[k]) : theta_[k] + step[k];
    if (parameters_.Positive(k)) {
      theta_[k] = std::max(theta_[k], options_.min_sigma);
    }
  }
}

Eigen::VectorXd TrainingRun::Chain() const {
  Eigen::VectorXd d = Eigen::VectorXd::Ones(theta_.size());
  for (int k = 0; k < parameters_.size(); ++k) {
    if (InLog(k)) d[k] = theta_[k];
  }
  return d;
}

TrainerSummary TrainingRun::Mle() {
  theta_ = parameters_.ToVector(MaximumLikelihoodModel(train_, parameters_));
  return Finish("closed form");
}

TrainerSummary TrainingRun::Given(const ObservationModel& model) {
  theta_ = parameters_.ToVector(model);
  return Finish("given");
}

TrainerSummary TrainingRun::Leo() {
  // The other entries than the sigmas stay at their initial values.
  const ModelParameters sigmas =
      parameters_.Sigmas(parameters_.ToModel(theta_));
  LearningProblem leo_problem = problem_;
  leo_problem.parameters = sigmas;
  leo_problem.anchor_weight = 0.0;
  Eigen::VectorXd sigma = sigmas.ToVector(parameters_.ToModel(theta_));
  Eigen::VectorXd w = sigma.cwiseAbs2().cwiseInverse();
  Adam adam(w.size());
  double lr = options_.leo_learning_rate;
  for (int it = 0; it < options_.iterations; ++it) {
    if (Cancelled()) {
      summary_.cancelled = true;
      return Finish("cancelled");
    }
    const auto t0 = Clock::now();
    LeoOptions leo = options_.leo;
    leo.seed = options_.leo.seed + static_cast<std::uint64_t>(it);
    const LeoGradient g =
        ComputeLeoGradient(leo_problem, w, leo, pool_, workspace_);
    w = (w + adam.Step(g.gradient, lr)).cwiseMax(leo.min_precision);
    lr *= options_.leo_decay;
    const bool go_on = Record(g.loss, g.smoothed, t0, theta_);
    sigma = w.cwiseInverse().cwiseSqrt();
    theta_ = parameters_.ToVector(sigmas.ToModel(sigma));
    if (!go_on) return Finish("stopped");
  }
  return Finish("iterations");
}

TrainerSummary TrainingRun::FirstOrder(const GradientOptions& gradient) {
  Adam adam(theta_.size());
  for (int it = 0; it < options_.iterations; ++it) {
    if (Cancelled()) {
      summary_.cancelled = true;
      return Finish("cancelled");
    }
    const auto t0 = Clock::now();
    const GradientResult g =
        ComputeGradient(problem_, theta_, gradient, pool_, workspace_);
    const Eigen::VectorXd grad = g.gradient.cwiseProduct(Chain());
    const Eigen::VectorXd step =
        options_.optimizer == Optimizer::kAdam
            ? adam.Step(grad, options_.learning_rate)
            : Eigen::VectorXd(-options_.learning_rate * grad);
    if (!Record(g.loss, g.smoothed, t0, theta_)) return Finish("stopped");
    ApplyStep(step);
    if (step.lpNorm<Eigen::Infinity>() < options_.step_tolerance) {
      return Finish("converged");
    }
  }
  return Finish("iterations");
}

bool TrainingRun::ScaleInvariant() const {
  // A kernel's threshold is in whitened units, so it breaks the invariance.
  if (problem_.lambda != 0.0 || problem_.anchor_weight != 0.0) return false;
  for (const Trajectory& t : train_) {
    for (const Factor& f : t.factors()) {
      if (!parameters_.Contains(f.type) || initial_.Robust(f.type).enabled()) {
        return false;
      }
    }
  }
  return true;
}

double TrainingRun::DampedStep(const GradientResult& g, bool scale_invariant,
                               const Eigen::VectorXd& trust,
                               int polish_iterations, double* mu,
                               bool* accepted) {
  const Eigen::VectorXd D = Chain();
  Eigen::MatrixXd jtj = g.jtj;
  Eigen::VectorXd jtr = g.jtr;
  problem_.Regularization(theta_, &jtr, &jtj);
  const Eigen::MatrixXd A = D.asDiagonal() * jtj * D.asDiagonal();
  const Eigen::VectorXd b = D.cwiseProduct(jtr);
  // The flat direction of the loss without λ: every σ scaled alike (1 in
  // log σ, θ itself in σ); the other entries do not move along it.
  const bool log_space = options_.positivity == Positivity::kLogSigma;
  Eigen::VectorXd flat = Eigen::VectorXd::Zero(theta_.size());
  for (int k = 0; k < parameters_.size(); ++k) {
    if (parameters_.IsSigma(k)) flat[k] = log_space ? 1.0 : theta_[k];
  }
  flat.normalize();
  const Eigen::VectorXd saved = theta_;
  *accepted = false;
  while (!*accepted) {
    Eigen::MatrixXd damped = A;
    damped.diagonal() += *mu * A.diagonal().cwiseMax(1e-12);
    Eigen::VectorXd step = damped.ldlt().solve(-b);
    if (scale_invariant) step -= flat * flat.dot(step);
    // A trust region on top of the damping (TrustRegion).
    double shrink = 1.0;
    for (int k = 0; k < parameters_.size(); ++k) {
      const double limit = InLog(k)                  ? 1.0
                           : parameters_.Positive(k) ? 0.5 * theta_[k]
                                                     : trust[k];
      if (std::abs(step[k]) > limit) {
        shrink = std::min(shrink, limit / std::abs(step[k]));
      }
    }
    step *= shrink;
    ApplyStep(step);
    double trial_loss = std::numeric_limits<double>::infinity();
    try {
      // The same smoother as the gradient's (polished alike), so that the
      // two losses compare.
      trial_loss =
          EvaluateLoss(problem_, theta_, pool_, workspace_, polish_iterations)
              .loss;
    } catch (const IndeterminateSystemError&) {
      // Sigmas so uneven that the smoother cannot solve: reject the step.
    }
    if (trial_loss < g.loss) {
      *accepted = true;
      *mu = std::max(*mu / 10.0, 1e-12);
      return trial_loss;
    }
    theta_ = saved;
    *mu *= 10.0;
    if (*mu > 1e8) break;
  }
  return g.loss;
}

TrainerSummary TrainingRun::LevenbergMarquardt(GradientOptions gradient) {
  gradient.want_jacobian = true;
  // Without regularization and with every factor's sigmas learned, scaling
  // all sigmas alike changes nothing: keep off that direction.
  const bool scale_invariant = ScaleInvariant();
  double mu = options_.lm_initial_damping;
  const Eigen::VectorXd trust = TrustRegion(parameters_, train_);
  for (int it = 0; it < options_.iterations; ++it) {
    if (Cancelled()) {
      summary_.cancelled = true;
      return Finish("cancelled");
    }
    const auto t0 = Clock::now();
    GradientResult g;
    try {
      g = ComputeGradient(problem_, theta_, gradient, pool_, workspace_);
    } catch (const IndeterminateSystemError& e) {
      // A perturbation of an accepted θ the smoother cannot solve (sigmas
      // drifted far apart along a direction the loss hardly sees): keep θ.
      return Finish(std::string("stopped: ") + e.what());
    }
    const Eigen::VectorXd saved = theta_;
    bool accepted = false;
    const double new_loss = DampedStep(
        g, scale_invariant, trust, gradient.polish_iterations, &mu, &accepted);
    if (!Record(g.loss, g.smoothed, t0, saved)) return Finish("stopped");
    if (!accepted) return Finish("no decrease");
    if (g.loss - new_loss <= options_.tolerance * g.loss) {
      return Finish("converged");
    }
  }
  return Finish("iterations");
}

}  // namespace sigmad::learn_internal
