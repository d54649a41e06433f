// Smoother options under which iSAM2 converges to the optimum of its graph:
// relinearize every pose on every update, back-substitute everything. The
// implicit-function gradient is exact only there.
#pragma once

#include "sigmad/solve/isam2_options.h"

namespace sigmad::testing {

inline Isam2Options ExactSmoother() {
  Isam2Options o;
  o.SetRelinearizeThreshold(0.0);
  o.relinearize_skip = 1;
  o.wildfire_threshold = 0.0;
  return o;
}

}  // namespace sigmad::testing
