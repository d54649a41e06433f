// Bearing and range z = (b, r) from pose x to a point p (an unknown
// landmark, a 2D point variable, or another robot's position): with
// d = R(x)ᵀ (p − t(x)) the point in x's frame,
//   e = (wrap(atan2(d_y, d_x) − z_b), ‖d‖ − z_r).
#pragma once

#include "sigmad/lie/se2.h"

namespace sigmad {

// A 2D point (a landmark) as the pose at it without rotation: all a
// bearing_range reads of its second variable is the position, and a right
// perturbation (ρ, 0) of that pose moves the point by ρ, so the pose's first
// two gradient entries and Jacobian columns are the point's. The exact
// Hessian, ift, LEO and the MLE read a landmark so with the SE(2) kernels.
inline SE2 PointAsPose(const Vector2& point) { return SE2(point, SO2()); }

// J_e_x: 2×3 with respect to a right perturbation of x; J_e_p: 2×2 with
// respect to p. At p = t(x) neither bearing nor range has a derivative:
// both are 0 there.
Vector2 BearingRangeError(const Vector2& z, const SE2& x, const Vector2& p,
                          Matrix23* J_e_x = nullptr, Matrix2* J_e_p = nullptr);

}  // namespace sigmad
