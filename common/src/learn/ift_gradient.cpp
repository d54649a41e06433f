#include "learn/ift_gradient.h"

#include "sigmad/error.h"
#include "sigmad/linear/normal_equations.h"

namespace sigmad {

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
  residual_.resize(3 * static_cast<Eigen::Index>(T));
  J_r_x_.resize(T);
  for (std::size_t t = 0; t < T; ++t) {
    const Vector3 r =
        trajectory.ground_truth[t].LocalCoordinates(estimate.pose_at_slot(t));
    const Eigen::Vector3d root = residual_weights.cwiseSqrt();
    residual_.segment<3>(3 * t) = root.cwiseProduct(r);
    J_r_x_[t] = root.asDiagonal() * SE2::RightJacobianInverse(r);
  }

  // Offsets of each learned type's first parameter.
  std::array<int, kNumFactorTypes> offset;
  offset.fill(-1);
  for (int k = 0; k < parameters.size(); ++k) {
    const int type = static_cast<int>(parameters.TypeOf(k));
    if (offset[type] < 0) offset[type] = k;
  }
  b_ = Eigen::MatrixXd::Zero(residual_.size(), parameters.size());
  for (const Factor& f : graph) {
    const int first = offset[static_cast<int>(f.type)];
    if (first < 0) continue;
    const std::size_t s0 = estimate.Slot(f.keys[0]);
    const bool binary = f.arity() == 2;
    const std::size_t s1 = binary ? estimate.Slot(f.keys[1]) : s0;
    Matrix3 J0, J1;
    const Vector3 e = FactorError(f, estimate.pose_at_slot(s0),
                                  binary ? &estimate.pose_at_slot(s1) : nullptr,
                                  &J0, binary ? &J1 : nullptr);
    const Vector3& sigma = f.noise.sigmas();
    for (int d = 0; d < f.dim(); ++d) {
      const double c = 2.0 * e[d] / (sigma[d] * sigma[d] * sigma[d]);
      b_.col(first + d).segment<3>(3 * s0) += J0.row(d).transpose() * c;
      if (binary) {
        b_.col(first + d).segment<3>(3 * s1) += J1.row(d).transpose() * c;
      }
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
