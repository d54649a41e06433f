#include "sigmad/graph/bearing_range_factor.h"

#include <cmath>

namespace sigmad {

Vector2 BearingRangeError(const Vector2& z, const SE2& x, const Vector2& p,
                          Matrix23* J_e_x, Matrix2* J_e_p) {
  const Matrix2 R = x.rotation().Matrix();
  const Vector2 d = R.transpose() * (p - x.translation());
  const double r2 = d.squaredNorm();
  const double r = std::sqrt(r2);
  const double bearing = std::atan2(d.y(), d.x());
  if (J_e_x || J_e_p) {
    // ∂(b, r)/∂d: b = atan2(d_y, d_x) gives (−d_y, d_x)/r², r gives dᵀ/r.
    Matrix2 J_e_d = Matrix2::Zero();
    if (r > 0.0) {
      J_e_d << -d.y() / r2, d.x() / r2, d.x() / r, d.y() / r;
    }
    if (J_e_x) {
      // x ⊕ (ρ, φ): d ≈ d − ρ − φ (−d_y, d_x), so ∂d/∂ρ = −I and
      // ∂d/∂φ = (d_y, −d_x).
      J_e_x->leftCols<2>() = -J_e_d;
      J_e_x->col(2) = J_e_d * Vector2(d.y(), -d.x());
    }
    if (J_e_p) *J_e_p = J_e_d * R.transpose();  // ∂d/∂p = Rᵀ
  }
  return {WrapAngle(bearing - z.x()), r - z.y()};
}

}  // namespace sigmad
