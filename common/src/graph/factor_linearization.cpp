#include "sigmad/graph/factor_linearization.h"

#include <cmath>
#include <string>

#include "sigmad/error.h"

namespace sigmad {

double WhitenedCost(const RobustKernel& robust, double r2) {
  return robust.enabled() ? robust.Cost(std::sqrt(r2)) : 0.5 * r2;
}

WhitenedFactor LinearizeFactor(const Factor& factor, const SE2& x0,
                               const SE2* x1) {
  Matrix3 J0, J1;
  const bool binary = factor.arity() == 2;
  const Vector3 e = FactorError(factor, x0, x1, &J0, binary ? &J1 : nullptr);
  return Whiten<3, 3, 3>(factor, e, J0, binary ? &J1 : nullptr);
}

WhitenedBlocks<2, 3, 2> LinearizeFactor(const Factor& factor, const SE2& x0,
                                        const Vector2& point) {
  Matrix23 J0;
  Matrix2 J1;
  const Vector2 e =
      BearingRangeError(factor.BearingRangeCorrected(), x0, point, &J0, &J1);
  return Whiten<2, 3, 2>(factor, e, J0, &J1);
}

void CheckFactorKinds(const Factor& factor, const Values& values,
                      std::size_t slot0, std::size_t slot1) {
  if (values.all_poses()) return;
  const VariableKind k0 = values.kind(slot0);
  const VariableKind k1 = values.kind(slot1);
  if (FactorTakesKinds(factor.type, k0, k1)) return;
  const bool first = !FactorTakesFirstKind(factor.type, k0);
  const Key key = factor.keys[first ? 0 : 1];
  std::string takes;
  if (first && factor.type == FactorType::kRange) {
    takes = "an SE(2) or SE(3) pose there";
  } else if (!first && factor.type == FactorType::kBearingRange) {
    takes = "an SE(2) pose or a 2D point there";
  } else if (!first && factor.type == FactorType::kRange) {
    takes = "a pose of the first one's kind there";
  } else {
    takes = FactorIs3d(factor.type) ? "SE(3) poses there" : "SE(2) poses there";
  }
  throw InvalidArgumentError(std::string(FactorTypeName(factor.type)) +
                             " factor on variable " + std::to_string(key) +
                             ", a " + std::string(KindName(first ? k0 : k1)) +
                             ": it takes " + takes);
}

Eigen::Matrix<double, 6, 1> FactorCostGradient(const Factor& factor,
                                               const SE2& x0, const SE2* x1,
                                               double* cost) {
  const WhitenedFactor w = LinearizeFactor(factor, x0, x1);
  if (cost) *cost = w.cost;
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  g.head<3>() = w.A0.transpose() * w.b;
  if (factor.arity() == 2) g.tail<3>() = w.A1.transpose() * w.b;
  return g;
}

double FactorCost(const Factor& factor, const SE2& x0, const SE2* x1) {
  const Vector3 e = FactorError(factor, x0, x1);
  return WhitenedCost(factor.robust(), factor.noise.SquaredMahalanobis(e));
}

double FactorCost(const Factor& factor, const Values& values, std::size_t s0,
                  std::size_t s1) {
  if (!values.all_poses() && values.kind(s0) == VariableKind::kPose3) {
    double cost = 0.0;
    VisitLinearized(factor, values, s0, s1,
                    [&](const auto& w) { cost = w.cost; });
    return cost;
  }
  if (!values.all_poses() && values.kind(s1) == VariableKind::kPoint2) {
    const Vector2 e =
        BearingRangeError(factor.BearingRangeCorrected(),
                          values.pose_at_slot(s0), values.point2_at_slot(s1));
    const Vector2 w = factor.noise.inv_sigmas().head<2>().cwiseProduct(e);
    return WhitenedCost(factor.robust(), w.squaredNorm());
  }
  return FactorCost(factor, values.pose_at_slot(s0),
                    factor.arity() == 2 ? &values.pose_at_slot(s1) : nullptr);
}

Vector6 FactorErrorAt(const Factor& factor, const Values& values) {
  const std::size_t s0 = values.Slot(factor.keys[0]);
  const bool binary = factor.arity() == 2;
  const std::size_t s1 = binary ? values.Slot(factor.keys[1]) : s0;
  CheckFactorKinds(factor, values, s0, s1);
  if (!values.all_poses() && values.kind(s0) == VariableKind::kPose3) {
    return FactorError(factor, values.pose3_at_slot(s0),
                       binary ? &values.pose3_at_slot(s1) : nullptr);
  }
  Vector6 e = Vector6::Zero();
  if (binary && values.kind(s1) == VariableKind::kPoint2) {
    const SE2 landmark = PointAsPose(values.point2_at_slot(s1));
    e.head<3>() = FactorError(factor, values.pose_at_slot(s0), &landmark);
  } else {
    e.head<3>() = FactorError(factor, values.pose_at_slot(s0),
                              binary ? &values.pose_at_slot(s1) : nullptr);
  }
  return e;
}

}  // namespace sigmad
