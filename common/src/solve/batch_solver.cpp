#include "sigmad/solve/batch_solver.h"

#include <chrono>
#include <cmath>
#include <sstream>

#include "sigmad/error.h"
#include "sigmad/linear/normal_equations.h"
#include "sigmad/linear/sparse_cholesky.h"

namespace sigmad {
namespace {

using Clock = std::chrono::steady_clock;

// x ⊕ δ for every slot.
void Retract(const Values& from, const NormalEquations& normal,
             const Eigen::VectorXd& delta, Values* to) {
  for (std::size_t s = 0; s < from.size(); ++s) {
    to->AssignRetracted(from, s, delta.data() + normal.offset(s));
  }
}

[[noreturn]] void ThrowIndeterminate(const Values& values,
                                     const NormalEquations& normal,
                                     Eigen::Index column) {
  const std::size_t slot = normal.SlotOfColumn(column);
  const Key key = slot < values.size() ? values.keys()[slot] : 0;
  const std::string what =
      slot < values.size() && values.kind(slot) != VariableKind::kPose2
          ? "variable " + std::to_string(key) + " (a " +
                std::string(KindName(values.kind(slot))) + ")"
          : "pose " + std::to_string(key);
  throw IndeterminateSystemError(
      key, "the system is indeterminate at " + what + " (component " +
               std::to_string(column - normal.offset(slot)) +
               "): it is not constrained by its factors; add a prior or "
               "connect it");
}

}  // namespace

std::string BatchSolverOptions::Validate() const {
  if (max_iterations < 0) return "max_iterations must be >= 0";
  if (!(relative_error_tol >= 0.0)) return "relative_error_tol must be >= 0";
  if (!(absolute_error_tol >= 0.0)) return "absolute_error_tol must be >= 0";
  if (!(step_tol >= 0.0)) return "step_tol must be >= 0";
  if (method == Method::kLevenbergMarquardt) {
    if (!(lambda_initial > 0.0)) return "lambda_initial must be > 0";
    if (!(lambda_factor > 1.0)) return "lambda_factor must be > 1";
    if (!(lambda_min > 0.0) || !(lambda_max >= lambda_min)) {
      return "need 0 < lambda_min <= lambda_max";
    }
    if (!(min_diagonal > 0.0)) return "min_diagonal must be > 0";
  }
  return {};
}

const char* TerminationName(Termination termination) {
  switch (termination) {
    case Termination::kRelativeDecrease:
      return "relative_decrease";
    case Termination::kAbsoluteError:
      return "absolute_error";
    case Termination::kSmallStep:
      return "small_step";
    case Termination::kMaxIterations:
      return "max_iterations";
    case Termination::kNoDecrease:
      return "no_decrease";
  }
  return "unknown";
}

std::string BatchSolverSummary::Report() const {
  std::ostringstream out;
  out << iterations << " iterations (" << linear_solves
      << " linear solves), error " << initial_error << " -> " << final_error
      << " in " << solve_s << " s, " << TerminationName(termination);
  return out.str();
}

BatchSolverSummary SolveBatch(const FactorGraph& graph, Values* values,
                              const BatchSolverOptions& options) {
  if (std::string problem = options.Validate(); !problem.empty()) {
    throw InvalidArgumentError("batch solver options: " + problem);
  }
  const auto start = Clock::now();
  const bool lm =
      options.method == BatchSolverOptions::Method::kLevenbergMarquardt;

  NormalEquations normal(graph, *values);
  SparseCholesky cholesky;
  Eigen::SparseMatrix<double> damped;
  Values candidate = *values;

  BatchSolverSummary summary;
  double error = normal.Assemble(graph, *values);
  summary.initial_error = error;
  double lambda = options.lambda_initial;

  auto finish = [&](Termination reason) {
    summary.termination = reason;
    summary.final_error = error;
    summary.solve_s =
        std::chrono::duration<double>(Clock::now() - start).count();
    return summary;
  };

  if (error <= options.absolute_error_tol) {
    return finish(Termination::kAbsoluteError);
  }
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    // Find a step that lowers the error: one Gauss-Newton step, or LM trials
    // with growing λ.
    Eigen::VectorXd delta;
    double new_error = 0.0;
    while (true) {
      const Eigen::SparseMatrix<double>* system = &normal.hessian();
      if (lm) {
        normal.Damped(lambda, options.min_diagonal, &damped);
        system = &damped;
      }
      if (!cholesky.analyzed()) cholesky.Analyze(*system);
      ++summary.linear_solves;
      const bool ok = cholesky.Factorize(*system);
      if (ok) {
        delta = cholesky.Solve(-normal.gradient());
        Retract(*values, normal, delta, &candidate);
        new_error = graph.Error(candidate);
      }
      if (!lm) {
        if (!ok) ThrowIndeterminate(*values, normal, cholesky.failed_column());
        if (!(new_error <= error)) return finish(Termination::kNoDecrease);
        break;
      }
      if (ok && new_error < error) {
        lambda = std::max(lambda / options.lambda_factor, options.lambda_min);
        break;
      }
      lambda *= options.lambda_factor;
      if (lambda > options.lambda_max) {
        return finish(Termination::kNoDecrease);
      }
    }

    std::swap(*values, candidate);
    const double decrease = error - new_error;
    error = normal.Assemble(graph, *values);
    ++summary.iterations;
    if (error <= options.absolute_error_tol) {
      return finish(Termination::kAbsoluteError);
    }
    if (decrease <= options.relative_error_tol * (error + decrease)) {
      return finish(Termination::kRelativeDecrease);
    }
    if (delta.lpNorm<Eigen::Infinity>() <= options.step_tol) {
      return finish(Termination::kSmallStep);
    }
  }
  return finish(Termination::kMaxIterations);
}

}  // namespace sigmad
