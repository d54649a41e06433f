// The gradient of a learning problem at a converged smoother (15 full
// relinearizations after each replay), where ift and finite differences
// must agree.
#pragma once

#include "sigmad/learn/gradient.h"

namespace sigmad::testing {

inline GradientResult ConvergedGradient(const LearningProblem& problem,
                                        const Eigen::VectorXd& theta,
                                        GradientMethod method) {
  ThreadPool pool(2);
  LearningWorkspace workspace(problem.smoother, pool.workers());
  GradientOptions options;
  options.method = method;
  options.polish_iterations = 15;
  return ComputeGradient(problem, theta, options, pool, workspace);
}

}  // namespace sigmad::testing
