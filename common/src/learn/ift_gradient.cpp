#include "learn/ift_gradient.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "sigmad/error.h"
#include "sigmad/graph/factor_linearization.h"
#include "sigmad/graph/factor_quantity.h"
#include "sigmad/graph/pose_space.h"
#include "sigmad/learn/tracking_loss.h"
#include "sigmad/linear/normal_equations.h"

namespace sigmad {
namespace {

// The relative step of the local differences in a factor's quantity.
constexpr double kLocalStep = 1e-5;

Factor With(Factor f, Quantity q, int d, double value) {
  switch (q) {
    case Quantity::kSigma: {
      Eigen::VectorXd sigmas = f.noise.SigmasVector();
      sigmas[d] = value;
      f.noise = DiagonalNoise(sigmas);
      break;
    }
    case Quantity::kBias:
      f.set_bias_component(d, value);
      break;
    case Quantity::kScale:
      f.scale = value;
      break;
    case Quantity::kRobust:
      f.set_robust({f.robust().kind, value});
      break;
  }
  return f;
}

}  // namespace

IftSensitivity::IftSensitivity(const Trajectory& trajectory,
                               const ObservationModel& model,
                               const ModelParameters& parameters,
                               const Values& estimate,
                               const Eigen::Vector3d& residual_weights)
    : m_(parameters.size()) {
  FactorGraph graph = trajectory.Graph();
  model.Apply(graph);
  FactorHessian(graph, estimate);
  TrackingResidual(trajectory, estimate, residual_weights);
  const Eigen::VectorXd theta = parameters.ToVector(model);
  for (const Factor& f : graph) {
    AddFactorPieces(f, estimate, parameters, theta);
  }
}

void IftSensitivity::FactorHessian(const FactorGraph& graph,
                                   const Values& estimate) {
  // The exact Hessian ∂h/∂x; Gauss-Newton's JᵀWJ when it is not positive
  // definite (far from an optimum).
  NormalEquations normal(graph, estimate);
  normal.AssembleExactHessian(graph, estimate);
  if (!cholesky_.Factorize(normal.hessian())) {
    normal.Assemble(graph, estimate);
  }
  if (!cholesky_.analyzed() || !cholesky_.Factorize(normal.hessian())) {
    const Key key =
        estimate.keys()[normal.SlotOfColumn(cholesky_.failed_column())];
    throw IndeterminateSystemError(
        key, "ift: the information matrix is singular at pose " +
                 std::to_string(key));
  }
  dim_ = normal.hessian().rows();
}

void IftSensitivity::TrackingResidual(const Trajectory& trajectory,
                                      const Values& estimate,
                                      const Eigen::Vector3d& residual_weights) {
  if (trajectory.is_se3()) {
    AddPoseResiduals<SE3>(trajectory, estimate, residual_weights);
  } else {
    AddPoseResiduals<SE2>(trajectory, estimate, residual_weights);
  }
}

template <typename Pose>
void IftSensitivity::AddPoseResiduals(const Trajectory& trajectory,
                                      const Values& estimate,
                                      const Eigen::Vector3d& residual_weights) {
  // The poses in slot order (pose t before pose t + 1), landmarks skipped.
  constexpr VariableKind kKind = PoseSpace<Pose>::kKind;
  constexpr int D = KindDim(kKind);
  using Weights = Eigen::Matrix<double, D, 1>;
  Weights root;
  if constexpr (D == 6) {
    root = Se3ResidualWeights(residual_weights).cwiseSqrt();
  } else {
    root = residual_weights.cwiseSqrt();
  }
  std::size_t T = 0;
  for (std::size_t s = 0; s < estimate.size(); ++s) {
    T += estimate.kind(s) == kKind ? 1 : 0;
  }
  residual_.resize(D * static_cast<Eigen::Index>(T));
  poses_.resize(T);
  std::size_t t = 0;
  for (std::size_t s = 0; s < estimate.size(); ++s) {
    if (estimate.kind(s) != kKind) continue;
    Eigen::Matrix<double, D, D> J;
    Eigen::Matrix<double, D, 1> r;
    if constexpr (D == 6) {
      r = PoseTrackingResidual(estimate.pose3_at_slot(s),
                               trajectory.ground_truth3[t],
                               trajectory.ground_truth_heading, &J);
    } else {
      r = PoseTrackingResidual(estimate.pose_at_slot(s),
                               trajectory.ground_truth[t],
                               trajectory.ground_truth_heading, &J);
    }
    residual_.segment<D>(D * t) = root.cwiseProduct(r);
    poses_[t].J.topLeftCorner<D, D>() = root.asDiagonal() * J;
    poses_[t].offset = estimate.offset(s);
    poses_[t].dim = D;
    ++t;
  }
}

namespace {

// −∂g/∂q by a central difference of g in q alone (poses of either space:
// g has 6 or 12 entries).
template <typename Pose>
Eigen::Matrix<double, 12, 1> DifferencePiece(const Factor& f, Quantity q, int d,
                                             const Pose& x0, const Pose* x1) {
  const double value = FactorQuantity(f, q, d);
  const double h = q == Quantity::kBias
                       ? std::max(kLocalStep * std::abs(value), kLocalStep)
                       : kLocalStep * value;
  const auto g = (-(FactorCostGradient(With(f, q, d, value + h), x0, x1) -
                    FactorCostGradient(With(f, q, d, value - h), x0, x1)) /
                  (2.0 * h))
                     .eval();
  Eigen::Matrix<double, 12, 1> b = Eigen::Matrix<double, 12, 1>::Zero();
  b.head<std::remove_cvref_t<decltype(g)>::RowsAtCompileTime>() = g;
  return b;
}

// −∂g/∂q of factor f's exact cost gradient g at (x0, x1) in its quantity q
// (component d): analytic for a sigma without a kernel, −2σ_d⁻³ J[d]ᵀ e[d]
// (SE(2) from the unwhitened error, SE(3) from the whitened blocks, the
// same as 2/σ_d A[d]ᵀ b[d]); a central difference of g in q otherwise.
Eigen::Matrix<double, 12, 1> LocalPiece(const Factor& f, Quantity q, int d,
                                        const SE2& x0, const SE2* x1) {
  Eigen::Matrix<double, 12, 1> b = Eigen::Matrix<double, 12, 1>::Zero();
  if (q == Quantity::kSigma && !f.robust().enabled()) {
    Matrix3 J0, J1;
    const Vector3 e = FactorError(f, x0, x1, &J0, x1 ? &J1 : nullptr);
    const double sigma = f.noise.sigmas()[d];
    const double c = 2.0 * e[d] / (sigma * sigma * sigma);
    b.head<3>() = J0.row(d).transpose() * c;
    b.segment<3>(3) = x1 ? Vector3(J1.row(d).transpose() * c) : Vector3::Zero();
    return b;
  }
  return DifferencePiece(f, q, d, x0, x1);
}

Eigen::Matrix<double, 12, 1> LocalPiece(const Factor& f, Quantity q, int d,
                                        const SE3& x0, const SE3* x1) {
  Eigen::Matrix<double, 12, 1> b = Eigen::Matrix<double, 12, 1>::Zero();
  if (q == Quantity::kSigma && !f.robust().enabled()) {
    const double sigma = f.noise.InvSigmas<6>()[d];  // 1/σ_d
    VisitLinearized3(f, x0, x1, [&](const auto& w) {
      b.head<6>() = 2.0 * sigma * w.A0.row(d).transpose() * w.b[d];
      if (x1) b.tail<6>() = 2.0 * sigma * w.A1.row(d).transpose() * w.b[d];
    });
    return b;
  }
  return DifferencePiece(f, q, d, x0, x1);
}

}  // namespace

void IftSensitivity::AddFactorPieces(const Factor& f, const Values& estimate,
                                     const ModelParameters& parameters,
                                     const Eigen::VectorXd& theta) {
  Piece piece;
  piece.binary = f.arity() == 2;
  const std::size_t s0 = estimate.Slot(f.keys[0]);
  const std::size_t s1 = piece.binary ? estimate.Slot(f.keys[1]) : s0;
  piece.o0 = estimate.offset(s0);
  piece.o1 = estimate.offset(s1);
  piece.dim0 = estimate.dim(s0);
  piece.dim1 = estimate.dim(s1);
  const bool se3 = piece.dim0 == 6;
  const SE2 landmark =
      piece.dim1 == 2 ? PointAsPose(estimate.point2_at_slot(s1)) : SE2();
  const auto local = [&](Quantity q, int d) {
    if (se3) {
      return LocalPiece(f, q, d, estimate.pose3_at_slot(s0),
                        piece.binary ? &estimate.pose3_at_slot(s1) : nullptr);
    }
    const SE2* x1 = !piece.binary     ? nullptr
                    : piece.dim1 == 2 ? &landmark
                                      : &estimate.pose_at_slot(s1);
    return LocalPiece(f, q, d, estimate.pose_at_slot(s0), x1);
  };
  // The factor's quantities some entry reaches, each computed once:
  // slot = component for a sigma (0-5), 6 + quantity otherwise, 10 for a
  // second bias component.
  std::array<int, 11> piece_of_slot;
  piece_of_slot.fill(-1);
  for (int k = 0; k < m_; ++k) {
    if (parameters.TypeOf(k) != f.type) continue;
    const Quantity q = parameters.QuantityOf(k);
    const int d = parameters.ComponentOf(k);
    const int slot = q == Quantity::kSigma            ? d
                     : q == Quantity::kBias && d == 1 ? 10
                                                      : 6 + static_cast<int>(q);
    if (piece_of_slot[slot] < 0) {
      piece.b = local(q, d);
      piece_of_slot[slot] = static_cast<int>(pieces_.size());
      pieces_.push_back(piece);
    }
    const double chain = parameters.Chain(k, f, theta);
    if (chain != 0.0) terms_.push_back({k, piece_of_slot[slot], chain});
  }
}

Eigen::MatrixXd IftSensitivity::RightHandSides() const {
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(dim_, m_);
  for (const Term& term : terms_) {
    const Piece& p = pieces_[term.piece];
    b.col(term.k).segment(p.o0, p.dim0) += term.chain * p.b.head(p.dim0);
    if (p.binary) {
      b.col(term.k).segment(p.o1, p.dim1) +=
          term.chain * p.b.segment(p.dim0, p.dim1);
    }
  }
  return b;
}

Eigen::MatrixXd IftSensitivity::Jacobian() {
  const Eigen::MatrixXd b = RightHandSides();
  Eigen::MatrixXd S(residual_.size(), b.cols());
  for (Eigen::Index k = 0; k < b.cols(); ++k) {
    const Eigen::VectorXd dx = cholesky_.Solve(b.col(k));
    for (std::size_t t = 0; t < poses_.size(); ++t) {
      const PoseResidual& p = poses_[t];
      if (p.dim == 6) {
        S.col(k).segment<6>(6 * t) = p.J * dx.segment<6>(p.offset);
      } else {
        S.col(k).segment<3>(3 * t) =
            p.J.topLeftCorner<3, 3>() * dx.segment<3>(p.offset);
      }
    }
  }
  return S;
}

Eigen::VectorXd IftSensitivity::AdjointGradient() {
  Eigen::VectorXd g = Eigen::VectorXd::Zero(dim_);
  for (std::size_t t = 0; t < poses_.size(); ++t) {
    const PoseResidual& p = poses_[t];
    if (p.dim == 6) {
      g.segment<6>(p.offset) = p.J.transpose() * residual_.segment<6>(6 * t);
    } else {
      g.segment<3>(p.offset) =
          p.J.topLeftCorner<3, 3>().transpose() * residual_.segment<3>(3 * t);
    }
  }
  const Eigen::VectorXd v = cholesky_.Solve(g);
  // bₖᵀv = Σ chain · (piece bᵀ v): one dot per factor quantity.
  std::vector<double> piece_dot(pieces_.size());
  for (std::size_t i = 0; i < pieces_.size(); ++i) {
    const Piece& p = pieces_[i];
    if (p.dim0 == 6) {
      piece_dot[i] = p.b.head<6>().dot(v.segment<6>(p.o0));
      if (p.binary) piece_dot[i] += p.b.tail<6>().dot(v.segment<6>(p.o1));
      continue;
    }
    piece_dot[i] = p.b.head<3>().dot(v.segment<3>(p.o0));
    if (p.binary && p.dim1 == 3) {
      piece_dot[i] += p.b.segment<3>(3).dot(v.segment<3>(p.o1));
    } else if (p.binary) {
      piece_dot[i] += p.b.segment<2>(3).dot(v.segment<2>(p.o1));
    }
  }
  Eigen::VectorXd out = Eigen::VectorXd::Zero(m_);
  for (const Term& term : terms_)
    out[term.k] += term.chain * piece_dot[term.piece];
  return out;
}

}  // namespace sigmad
