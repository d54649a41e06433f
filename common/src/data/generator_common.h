// Pieces shared by the dataset generators (nav2d.cpp, city.cpp).
#pragma once

#include <Eigen/Core>
#include <string>

#include "sigmad/data/random.h"

namespace sigmad {

// Empty when all three sigmas are finite and > 0, else
// "<field>[i] must be finite and > 0, got v".
std::string CheckSigmas(const char* field, const Eigen::Vector3d& sigmas);

// (σx nx, σy ny, σθ nθ) with n ~ N(0, 1) drawn in the order x, y, θ.
Eigen::Vector3d ScaledNormal(Rng& rng, const Eigen::Vector3d& sigmas);

}  // namespace sigmad
