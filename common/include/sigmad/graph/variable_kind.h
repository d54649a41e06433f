// The kinds of variable a graph holds (DESIGN.md §3a). A kind fixes the
// variable's manifold, its tangent dimension and its ⊕ / ⊖: SE(2) poses
// (x, y, θ; the tangent (ρx, ρy, φ)), 2D points (x, y), 3D points
// (x, y, z), whose ⊕ is +, and SE(3) poses (lie/se3.h; the tangent
// (ρx, ρy, ρz, φx, φy, φz)). A variable's kind is given when its value is
// inserted (Values::Insert, Values::InsertPoint) and never changes; every
// part of the engine reads a variable through it, never assuming 3.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace sigmad {

enum class VariableKind : std::uint8_t {
  kPose2,   // SE(2) pose: tangent dimension 3
  kPoint2,  // 2D point (an unknown landmark): 2
  kPoint3,  // 3D point: 3
  kPose3,   // SE(3) pose: 6
};

inline constexpr int kNumVariableKinds = 4;

// The tangent dimension: 3, 2, 3, 6.
constexpr int KindDim(VariableKind kind) {
  switch (kind) {
    case VariableKind::kPoint2:
      return 2;
    case VariableKind::kPose3:
      return 6;
    default:
      return 3;
  }
}

// "pose2", "point2", "point3", "pose3".
std::string_view KindName(VariableKind kind);
std::optional<VariableKind> ParseKind(std::string_view name);

}  // namespace sigmad
