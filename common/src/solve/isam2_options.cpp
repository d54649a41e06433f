#include "sigmad/solve/isam2_options.h"

#include <cmath>

namespace sigmad {

std::string Isam2Options::Validate() const {
  for (int i = 0; i < 3; ++i) {
    if (!(relinearize_threshold[i] >= 0.0) ||
        !std::isfinite(relinearize_threshold[i])) {
      return "relinearize_threshold must be finite and >= 0";
    }
  }
  if (relinearize_skip < 1) return "relinearize_skip must be >= 1";
  if (!(wildfire_threshold >= 0.0) || !std::isfinite(wildfire_threshold)) {
    return "wildfire_threshold must be finite and >= 0";
  }
  if (!(batch_fraction > 0.0)) return "batch_fraction must be > 0";
  return {};
}

}  // namespace sigmad
