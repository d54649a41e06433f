#include "learn/ift_gradient.h"

#include "sigmad/error.h"
#include "sigmad/graph/factor_linearization.h"
#include "sigmad/learn/tracking_loss.h"
#include "sigmad/linear/normal_equations.h"

namespace sigmad {
namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;

// The relative step of the local differences in θₖ.
constexpr double kLocalStep = 1e-5;

}  // namespace

IftSensitivity::IftSensitivity(const Trajectory& trajectory,
                               const ObservationModel& model,
                               const ModelParameters& parameters,
                               const Values& estimate,
                               const Eigen::Vector3d& residual_weights) {
  FactorGraph graph = trajectory.Graph();
  model.Apply(graph);
  // The exact Hessian ∂h/∂x; Gauss-Newton's JᵀWJ when it is not positive
  // definite (far from an optimum).
  NormalEquations normal(graph, estimate);
  normal.AssembleExactHessian(graph, estimate);
  if (!cholesky_.Factorize(normal.hessian())) {
    normal.Assemble(graph, estimate);
  }
  if (!cholesky_.analyzed() || !cholesky_.Factorize(normal.hessian())) {
    const Key key = estimate.keys()[cholesky_.failed_column() / 3];
    throw IndeterminateSystemError(
        key, "ift: the information matrix is singular at pose " +
                 std::to_string(key));
  }

  const std::size_t T = estimate.size();
  const Eigen::Vector3d root = residual_weights.cwiseSqrt();
  residual_.resize(3 * static_cast<Eigen::Index>(T));
  J_r_x_.resize(T);
  for (std::size_t t = 0; t < T; ++t) {
    Matrix3 J;
    const Vector3 r = PoseTrackingResidual(estimate.pose_at_slot(t),
                                           trajectory.ground_truth[t],
                                           trajectory.ground_truth_heading, &J);
    residual_.segment<3>(3 * t) = root.cwiseProduct(r);
    J_r_x_[t] = root.asDiagonal() * J;
  }

  // θ ± hₖeₖ as models, for the local differences.
  const int m = parameters.size();
  const Eigen::VectorXd theta = parameters.ToVector(model);
  std::vector<ObservationModel> plus(m), minus(m);
  Eigen::VectorXd h(m);
  for (int k = 0; k < m; ++k) {
    h[k] = parameters.Step(k, theta[k], kLocalStep);
    Eigen::VectorXd t = theta;
    t[k] = theta[k] + h[k];
    plus[k] = parameters.ToModel(t);
    t[k] = theta[k] - h[k];
    minus[k] = parameters.ToModel(t);
  }

  b_ = Eigen::MatrixXd::Zero(residual_.size(), m);
  for (const Factor& f : graph) {
    const std::size_t s0 = estimate.Slot(f.keys[0]);
    const bool binary = f.arity() == 2;
    const std::size_t s1 = binary ? estimate.Slot(f.keys[1]) : s0;
    const SE2& x0 = estimate.pose_at_slot(s0);
    const SE2* x1 = binary ? &estimate.pose_at_slot(s1) : nullptr;
    Matrix3 J0, J1;
    Vector3 e = Vector3::Zero();
    bool linearized = false;
    for (int k = 0; k < m; ++k) {
      if (parameters.TypeOf(k) != f.type) continue;
      Vector6 b = Vector6::Zero();
      if (parameters.IsSigma(k) && !f.robust.enabled()) {
        if (!linearized) {
          e = FactorError(f, x0, x1, &J0, binary ? &J1 : nullptr);
          linearized = true;
        }
        const int d = parameters.ComponentOf(k);
        const double sigma = f.noise.sigmas()[d];
        const double c = 2.0 * e[d] / (sigma * sigma * sigma);
        b.head<3>() = J0.row(d).transpose() * c;
        if (binary) b.tail<3>() = J1.row(d).transpose() * c;
      } else {
        Factor up = f, down = f;
        plus[k].Apply(up);
        minus[k].Apply(down);
        b = -(FactorCostGradient(up, x0, x1) -
              FactorCostGradient(down, x0, x1)) /
            (2.0 * h[k]);
      }
      b_.col(k).segment<3>(3 * s0) += b.head<3>();
      if (binary) b_.col(k).segment<3>(3 * s1) += b.tail<3>();
    }
  }
}

Eigen::MatrixXd IftSensitivity::Jacobian() {
  Eigen::MatrixXd S(b_.rows(), b_.cols());
  for (Eigen::Index k = 0; k < b_.cols(); ++k) {
    const Eigen::VectorXd dx = cholesky_.Solve(b_.col(k));
    for (std::size_t t = 0; t < J_r_x_.size(); ++t) {
      S.col(k).segment<3>(3 * t) = J_r_x_[t] * dx.segment<3>(3 * t);
    }
  }
  return S;
}

Eigen::VectorXd IftSensitivity::AdjointGradient() {
  Eigen::VectorXd g(residual_.size());
  for (std::size_t t = 0; t < J_r_x_.size(); ++t) {
    g.segment<3>(3 * t) = J_r_x_[t].transpose() * residual_.segment<3>(3 * t);
  }
  const Eigen::VectorXd v = cholesky_.Solve(g);
  return b_.transpose() * v;
}

}  // namespace sigmad
