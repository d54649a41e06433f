#include "sigmad/graph/pose_factor.h"

namespace sigmad {

Vector3 PoseError(const SE2& z, const SE2& x, Matrix3* J_e_x) {
  // e = Log(z⁻¹x); d(z⁻¹x)/dx = I, so de/dx = Jr⁻¹(e).
  return z.Between(x).Log(J_e_x);
}

}  // namespace sigmad
