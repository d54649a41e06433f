// The space a trajectory's poses live in, SE(2) or SE(3), as the code that
// is the same in both reads it (DESIGN.md §3a): the pose's variable kind
// and what each factor type says of the pose it arrives with (a relative
// motion from the previous pose, an absolute pose, a position). A guess,
// a replay or a tracking loss is written once over PoseSpace<Pose>.
#pragma once

#include "sigmad/graph/factor.h"
#include "sigmad/graph/variable_kind.h"
#include "sigmad/lie/se2.h"
#include "sigmad/lie/se3.h"

namespace sigmad {

template <typename Pose>
struct PoseSpace;

template <>
struct PoseSpace<SE2> {
  static constexpr VariableKind kKind = VariableKind::kPose2;
  // A factor that measures keys[1] from keys[0] (any binary one: what the
  // 2D guess has always read).
  static bool Relative(const Factor& f) { return f.arity() == 2; }
  static SE2 Measured(const Factor& f) { return f.z; }
  static bool Absolute(const Factor& f) {
    return f.type == FactorType::kGps || f.type == FactorType::kPrior;
  }
  static bool Position(const Factor& f) { return f.type == FactorType::kGpsXy; }
  // The measured position with `orientation`'s rotation.
  static SE2 AtPosition(const Factor& f, const SE2& orientation) {
    return SE2(f.z_xy, orientation.rotation());
  }
};

template <>
struct PoseSpace<SE3> {
  static constexpr VariableKind kKind = VariableKind::kPose3;
  static bool Relative(const Factor& f) {
    return f.type == FactorType::kOdom3 || f.type == FactorType::kBetween3;
  }
  static SE3 Measured(const Factor& f) { return f.pose3_z(); }
  static bool Absolute(const Factor& f) {
    return f.type == FactorType::kGps3 || f.type == FactorType::kPrior3;
  }
  static bool Position(const Factor& f) {
    return f.type == FactorType::kGpsXyz;
  }
  static SE3 AtPosition(const Factor& f, const SE3& orientation) {
    return SE3(f.point3_z(), orientation.rotation());
  }
};

}  // namespace sigmad
