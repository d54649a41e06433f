#include "sigmad/data/trajectory.h"

#include <algorithm>
#include <string>

#include "sigmad/error.h"

namespace sigmad {

void Trajectory::AddStep(std::span<const Factor> factors) {
  const Key step = num_steps();
  for (const Factor& f : factors) {
    // A late factor (newest pose already added) is fine; one on a pose
    // still to come is not.
    if (f.NewestKey() > step) {
      throw InvalidArgumentError(
          "step " + std::to_string(step) + " holds a " +
          std::string(FactorTypeName(f.type)) + " factor on pose " +
          std::to_string(f.NewestKey()) + ", which comes later");
    }
  }
  factors_.insert(factors_.end(), factors.begin(), factors.end());
  step_end_.push_back(factors_.size());
}

bool GroundTruthHeadingsKnown(std::span<const Trajectory> runs) {
  return std::all_of(runs.begin(), runs.end(), [](const Trajectory& t) {
    return t.ground_truth_heading;
  });
}

std::span<const Factor> Trajectory::StepFactors(std::size_t t) const {
  const std::size_t begin = t == 0 ? 0 : step_end_[t - 1];
  return {factors_.data() + begin, step_end_[t] - begin};
}

Values Trajectory::GroundTruthValues() const {
  Values values;
  values.Reserve(ground_truth.size());
  for (std::size_t t = 0; t < ground_truth.size(); ++t) {
    values.Insert(t, ground_truth[t]);
  }
  return values;
}

Values Trajectory::AbsoluteGuess() const {
  Values values;
  values.Reserve(num_steps());
  for (std::size_t t = 0; t < num_steps(); ++t) {
    const Factor* absolute = nullptr;
    const Factor* position = nullptr;
    const Factor* odom = nullptr;
    for (const Factor& f : StepFactors(t)) {
      if (f.NewestKey() != t) continue;  // a late factor says nothing of t
      if (f.type == FactorType::kGps || f.type == FactorType::kPrior) {
        absolute = &f;
      } else if (f.type == FactorType::kGpsXy) {
        position = &f;
      } else if (f.arity() == 2 && odom == nullptr && t > 0 &&
                 std::min(f.keys[0], f.keys[1]) == t - 1) {
        odom = &f;
      }
    }
    SE2 chained;
    if (odom) {
      const SE2& prev = values.At(t - 1);
      // z measures keys[1] from keys[0]; seen from the newer pose, invert it.
      chained = odom->keys[1] == t ? prev * odom->z : prev * odom->z.Inverse();
    }
    if (absolute) {
      values.Insert(t, absolute->z);
    } else if (position) {
      values.Insert(t, SE2(position->z_xy, chained.rotation()));
    } else {
      values.Insert(t, chained);
    }
  }
  return values;
}

}  // namespace sigmad
