// Relative-pose measurement z of x_j seen from x_i (odometry, loop closures):
//   e = Log(z⁻¹ ∘ xᵢ⁻¹ ∘ xⱼ).
#pragma once

#include "sigmad/lie/se2.h"

namespace sigmad {

Vector3 BetweenError(const SE2& z, const SE2& xi, const SE2& xj,
                     Matrix3* J_e_xi = nullptr, Matrix3* J_e_xj = nullptr);

}  // namespace sigmad
