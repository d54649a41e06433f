// Range z from pose x to a beacon at the known position b (UWB, sonar):
//   e = ‖t(x) − b‖ + β − z,   β the range bias of the observation model.
#pragma once

#include "sigmad/lie/se2.h"

namespace sigmad {

using RowVector3 = Eigen::RowVector3d;

// J_e_x: 1×3 with respect to a right perturbation of x. At t(x) = b the
// range has no derivative; J is 0 there.
double RangeError(double z, const Vector2& beacon, double bias, const SE2& x,
                  RowVector3* J_e_x = nullptr);

}  // namespace sigmad
