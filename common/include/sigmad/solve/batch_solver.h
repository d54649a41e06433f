// Batch nonlinear least squares over a whole factor graph: Gauss-Newton or
// Levenberg-Marquardt on the sparse normal equations, factored by CHOLMOD.
// The reference optimum for the incremental smoother and for the tests.
#pragma once

#include <string>

#include "sigmad/graph/factor_graph.h"
#include "sigmad/graph/values.h"

namespace sigmad {

struct BatchSolverOptions {
  enum class Method { kGaussNewton, kLevenbergMarquardt };

  Method method = Method::kLevenbergMarquardt;
  int max_iterations = 100;
  // Stop when an accepted step lowers the error by less than this fraction.
  double relative_error_tol = 1e-10;
  // Stop when the error falls below this.
  double absolute_error_tol = 1e-12;
  // Stop when the largest step component falls below this.
  double step_tol = 1e-10;
  // Levenberg-Marquardt damping schedule: H + λ diag(H), λ divided by
  // lambda_factor after an accepted step, multiplied after a rejected one.
  double lambda_initial = 1e-5;
  double lambda_factor = 10.0;
  double lambda_min = 1e-12;
  double lambda_max = 1e12;
  // Floor of the damping diagonal, so that unconstrained directions are
  // damped too.
  double min_diagonal = 1e-6;

  // Empty when usable, else what is wrong.
  std::string Validate() const;
};

enum class Termination {
  kRelativeDecrease,  // converged: the error stopped decreasing
  kAbsoluteError,     // converged: the error is (near) zero
  kSmallStep,         // converged: the step vanished
  kMaxIterations,     // iteration limit reached
  kNoDecrease,        // no step lowers the error (λ hit its maximum, or a
                      // Gauss-Newton step raised the error)
};

const char* TerminationName(Termination termination);

struct BatchSolverSummary {
  int iterations = 0;     // accepted steps
  int linear_solves = 0;  // factorizations, rejected LM trials included
  double initial_error = 0.0;
  double final_error = 0.0;
  double solve_s = 0.0;  // wall time
  Termination termination = Termination::kMaxIterations;

  bool converged() const {
    return termination == Termination::kRelativeDecrease ||
           termination == Termination::kAbsoluteError ||
           termination == Termination::kSmallStep;
  }
  std::string Report() const;  // one line for people
};

// Optimizes `values` in place; every key of the graph needs a value.
// Throws InvalidArgumentError for bad options and IndeterminateSystemError
// (naming the pose) when Gauss-Newton meets a rank-deficient system.
BatchSolverSummary SolveBatch(const FactorGraph& graph, Values* values,
                              const BatchSolverOptions& options = {});

}  // namespace sigmad
