#include "sigmad/graph/heading_factor.h"

namespace sigmad {

double HeadingError(double z, double bias, const SE2& x,
                    Eigen::RowVector3d* J_e_x) {
  // φ(x ∘ Exp(ξ)) = φ + ξ_φ.
  if (J_e_x) *J_e_x << 0.0, 0.0, 1.0;
  return WrapAngle(x.theta() + bias - z);
}

}  // namespace sigmad
