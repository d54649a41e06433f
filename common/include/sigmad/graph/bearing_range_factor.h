// Bearing and range z = (b, r) from pose x to a point p (an unknown
// landmark, a 2D point variable, or another robot's position): with
// d = R(x)ᵀ (p − t(x)) the point in x's frame,
//   e = (wrap(atan2(d_y, d_x) − z_b), ‖d‖ − z_r).
#pragma once

#include "sigmad/lie/se2.h"

namespace sigmad {

// J_e_x: 2×3 with respect to a right perturbation of x; J_e_p: 2×2 with
// respect to p. At p = t(x) neither bearing nor range has a derivative:
// both are 0 there.
Vector2 BearingRangeError(const Vector2& z, const SE2& x, const Vector2& p,
                          Matrix23* J_e_x = nullptr, Matrix2* J_e_p = nullptr);

}  // namespace sigmad
