// Heading z of pose x (a compass): e = wrap(φ(x) + β − z), β the heading
// bias of the observation model.
#pragma once

#include "sigmad/lie/se2.h"

namespace sigmad {

// J_e_x = [0 0 1] with respect to a right perturbation of x.
double HeadingError(double z, double bias, const SE2& x,
                    Eigen::RowVector3d* J_e_x = nullptr);

}  // namespace sigmad
