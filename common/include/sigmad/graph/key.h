// Variables are planar poses named by a non-negative integer key; in a
// trajectory, key t is the pose at step t.
#pragma once

#include <cstdint>

namespace sigmad {

using Key = std::uint64_t;

}  // namespace sigmad
