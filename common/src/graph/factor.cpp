#include "sigmad/graph/factor.h"

#include "sigmad/error.h"
#include "sigmad/graph/between_factor.h"
#include "sigmad/graph/pose_factor.h"
#include "sigmad/graph/position_factor.h"

namespace sigmad {
namespace {

Factor Make(FactorType type, Key i, Key j, const DiagonalNoise& noise) {
  if (noise.dim() != FactorDim(type)) {
    throw InvalidArgumentError(std::string(FactorTypeName(type)) +
                               " factor needs " +
                               std::to_string(FactorDim(type)) +
                               " sigmas, got " + std::to_string(noise.dim()));
  }
  if (FactorArity(type) == 2 && i == j) {
    throw InvalidArgumentError(std::string(FactorTypeName(type)) +
                               " factor joins pose " + std::to_string(i) +
                               " to itself");
  }
  Factor f;
  f.type = type;
  f.keys = {i, FactorArity(type) == 2 ? j : i};
  f.noise = noise;
  return f;
}

}  // namespace

Factor Factor::Odom(Key i, Key j, const SE2& z, const DiagonalNoise& noise) {
  Factor f = Make(FactorType::kOdom, i, j, noise);
  f.z = z;
  return f;
}

Factor Factor::Between(Key i, Key j, const SE2& z, const DiagonalNoise& noise) {
  Factor f = Make(FactorType::kBetween, i, j, noise);
  f.z = z;
  return f;
}

Factor Factor::Gps(Key i, const SE2& z, const DiagonalNoise& noise) {
  Factor f = Make(FactorType::kGps, i, i, noise);
  f.z = z;
  return f;
}

Factor Factor::GpsXy(Key i, const Vector2& z, const DiagonalNoise& noise) {
  Factor f = Make(FactorType::kGpsXy, i, i, noise);
  f.z_xy = z;
  return f;
}

Factor Factor::Prior(Key i, const SE2& z, const DiagonalNoise& noise) {
  Factor f = Make(FactorType::kPrior, i, i, noise);
  f.z = z;
  return f;
}

Vector3 FactorError(const Factor& factor, const SE2& x0, const SE2* x1,
                    Matrix3* J_e_x0, Matrix3* J_e_x1) {
  switch (factor.type) {
    case FactorType::kOdom:
    case FactorType::kBetween:
      return BetweenError(factor.z, x0, *x1, J_e_x0, J_e_x1);
    case FactorType::kGps:
    case FactorType::kPrior:
      return PoseError(factor.z, x0, J_e_x0);
    case FactorType::kGpsXy: {
      Matrix23 J;
      const Vector2 e = PositionError(factor.z_xy, x0, J_e_x0 ? &J : nullptr);
      if (J_e_x0) {
        J_e_x0->topRows<2>() = J;
        J_e_x0->row(2).setZero();
      }
      return {e.x(), e.y(), 0.0};
    }
  }
  return Vector3::Zero();
}

}  // namespace sigmad
