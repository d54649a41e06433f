// Absolute full-pose measurement z of x (gps as in nav2d, priors):
//   e = Log(z⁻¹ ∘ x).
#pragma once

#include "sigmad/lie/se2.h"

namespace sigmad {

Vector3 PoseError(const SE2& z, const SE2& x, Matrix3* J_e_x = nullptr);

}  // namespace sigmad
