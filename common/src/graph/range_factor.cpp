#include "sigmad/graph/range_factor.h"

namespace sigmad {

double RangeError(double z, const Vector2& beacon, double bias, const SE2& x,
                  RowVector3* J_e_x) {
  // t(x ∘ Exp(ξ)) ≈ t + R ρ, so d‖t − b‖/dξ = [uᵀR 0] with u = (t − b)/‖t − b‖.
  const Vector2 d = x.translation() - beacon;
  const double range = d.norm();
  if (J_e_x) {
    J_e_x->setZero();
    if (range > 0.0) {
      J_e_x->head<2>() = (d / range).transpose() * x.rotation().Matrix();
    }
  }
  return range + bias - z;
}

}  // namespace sigmad
