// Absolute position measurement z of x (a real GPS): e = t(x) − z.
#pragma once

#include "sigmad/lie/se2.h"

namespace sigmad {

Vector2 PositionError(const Vector2& z, const SE2& x,
                      Matrix23* J_e_x = nullptr);

}  // namespace sigmad
