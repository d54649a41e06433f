// Beacons: landmarks at surveyed positions (UWB radios, DESIGN.md §2),
// declared once per dataset or session and named by id in range factors.
#pragma once

#include <cstdint>
#include <map>

#include "sigmad/lie/se2.h"
#include "sigmad/lie/se3.h"

namespace sigmad {

// Beacon id → its position in the world frame.
using Beacons = std::map<std::int32_t, Vector2>;
// The same in 3D (the beacons of an se3 session, [x, y, z]).
using Beacons3 = std::map<std::int32_t, Vector3>;

}  // namespace sigmad
