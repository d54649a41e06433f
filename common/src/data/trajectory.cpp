#include "sigmad/data/trajectory.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "sigmad/error.h"

namespace sigmad {

void Trajectory::AddLandmark(const TrajectoryLandmark& landmark) {
  if (LandmarkIndex(landmark.key) >= 0) {
    throw InvalidArgumentError("landmark " + std::to_string(landmark.key) +
                               " is declared twice");
  }
  landmarks_.push_back(landmark);
}

int Trajectory::LandmarkIndex(Key key) const {
  for (std::size_t i = 0; i < landmarks_.size(); ++i) {
    if (landmarks_[i].key == key) return static_cast<int>(i);
  }
  return -1;
}

int Trajectory::LandmarkOf(const Factor& f) const {
  if (landmarks_.empty() || f.type != FactorType::kBearingRange ||
      f.arity() != 2) {
    return -1;
  }
  return LandmarkIndex(f.keys[1]);
}

Key Trajectory::ArrivalPose(const Factor& f) const {
  return LandmarkOf(f) >= 0 ? f.keys[0] : f.NewestKey();
}

Vector2 LandmarkGuess(const Factor& f, const SE2& observer) {
  const Vector2 z = f.BearingRangeCorrected();  // (bearing, range)
  return observer.TransformFrom(
      Vector2(z.y() * std::cos(z.x()), z.y() * std::sin(z.x())));
}

void Trajectory::AddStep(std::span<const Factor> factors) {
  const Key step = num_steps();
  for (const Factor& f : factors) {
    // A late factor (newest pose already added) is fine; one on a pose
    // still to come is not.
    if (ArrivalPose(f) > step) {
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
  for (const TrajectoryLandmark& l : landmarks_) {
    if (l.truth) values.InsertPoint(l.key, *l.truth);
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
  for (const Factor& f : factors_) {
    if (LandmarkOf(f) >= 0 && !values.Contains(f.keys[1])) {
      values.InsertPoint(f.keys[1], LandmarkGuess(f, values.At(f.keys[0])));
    }
  }
  return values;
}

}  // namespace sigmad
