// The space a session's poses live in (session.create's "space"): SE(2)
// poses [x, y, theta] or SE(3) poses [x, y, z, qw, qx, qy, qz]. It decides
// which factor types a reader of the session's messages takes.
#pragma once

#include <optional>
#include <string_view>

namespace sigmad {

enum class Space : unsigned char { kSe2, kSe3 };

// "se2", "se3".
constexpr std::string_view SpaceName(Space space) {
  return space == Space::kSe3 ? "se3" : "se2";
}
constexpr std::optional<Space> ParseSpace(std::string_view name) {
  if (name == "se2") return Space::kSe2;
  if (name == "se3") return Space::kSe3;
  return std::nullopt;
}

}  // namespace sigmad
