#include "sigmad/graph/position_factor.h"

namespace sigmad {

Vector2 PositionError(const Vector2& z, const SE2& x, Matrix23* J_e_x) {
  // t(x ∘ Exp(ξ)) ≈ t + R ρ: de/dx = [R 0].
  if (J_e_x) {
    J_e_x->leftCols<2>() = x.rotation().Matrix();
    J_e_x->col(2).setZero();
  }
  return x.translation() - z;
}

}  // namespace sigmad
