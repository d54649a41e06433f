#include "sigmad/solve/trajectory_replay.h"

#include <chrono>
#include <limits>

namespace sigmad {

SE2 PredictPose(std::span<const Factor> step_factors, Key t,
                const SE2* previous) {
  const Factor* absolute = nullptr;
  for (const Factor& f : step_factors) {
    if (previous && f.arity() == 2) {
      // z measures keys[1] from keys[0].
      if (f.keys[0] == t - 1 && f.keys[1] == t) return *previous * f.z;
      if (f.keys[1] == t - 1 && f.keys[0] == t) {
        return *previous * f.z.Inverse();
      }
    }
    if (!absolute &&
        (f.type == FactorType::kGps || f.type == FactorType::kPrior)) {
      absolute = &f;
    }
  }
  if (absolute) return absolute->z;
  for (const Factor& f : step_factors) {
    if (f.type == FactorType::kGpsXy) {
      return SE2(f.z_xy, previous ? previous->rotation() : SO2());
    }
  }
  return previous ? *previous : SE2();
}

void InsertFirstSeenLandmarks(const Trajectory& trajectory,
                              std::span<const Factor> factors, Key t,
                              const SE2& predicted, const Isam2& smoother,
                              std::vector<char>& seen, Values* values) {
  for (const Factor& f : factors) {
    const int l = trajectory.LandmarkOf(f);
    if (l < 0 || seen[l]) continue;
    seen[l] = 1;
    const SE2 observer =
        f.keys[0] == t ? predicted : smoother.Estimate(f.keys[0]);
    values->InsertPoint(f.keys[1], LandmarkGuess(f, observer));
  }
}

void ReplayTrajectory(const Trajectory& trajectory,
                      const ObservationModel* model, Isam2* smoother,
                      ReplayResult* result, const ReplayOptions& options) {
  using Clock = std::chrono::steady_clock;
  smoother->Reset();
  const std::size_t steps = trajectory.num_steps();
  smoother->Reserve(steps, trajectory.num_factors());
  result->online.clear();
  result->update_s.clear();
  std::vector<Factor> factors;
  Values new_values;
  SE2 previous;
  std::vector<char> seen(trajectory.landmarks().size(), 0);
  for (std::size_t t = 0; t < steps; ++t) {
    const std::span<const Factor> step = trajectory.StepFactors(t);
    factors.assign(step.begin(), step.end());
    if (model) {
      for (Factor& f : factors) model->Apply(f);
    }
    new_values.Clear();
    const SE2 predicted = PredictPose(step, t, t > 0 ? &previous : nullptr);
    new_values.Insert(t, predicted);
    if (!trajectory.landmarks().empty()) {
      InsertFirstSeenLandmarks(trajectory, factors, t, predicted, *smoother,
                               seen, &new_values);
    }
    const auto start =
        options.record_update_times ? Clock::now() : Clock::time_point();
    smoother->Update(factors, new_values);
    if (options.record_update_times) {
      result->update_s.push_back(
          std::chrono::duration<double>(Clock::now() - start).count());
    }
    previous = smoother->Estimate(t);
    if (options.record_online) result->online.push_back(previous);
  }
  smoother->EstimatePoses(&result->smoothed);
  EstimateLandmarks(trajectory, *smoother, &result->landmarks);
}

void EstimateLandmarks(const Trajectory& trajectory, const Isam2& smoother,
                       std::vector<Vector2>* landmarks) {
  const std::vector<TrajectoryLandmark>& declared = trajectory.landmarks();
  landmarks->assign(
      declared.size(),
      Vector2::Constant(std::numeric_limits<double>::quiet_NaN()));
  if (declared.empty()) return;
  const Values& theta = smoother.linearization_point();
  const std::vector<double>& delta = smoother.delta();
  for (std::size_t i = 0; i < declared.size(); ++i) {
    if (!theta.Contains(declared[i].key)) continue;
    const std::size_t s = theta.Slot(declared[i].key);
    (*landmarks)[i] =
        theta.point2_at_slot(s) +
        Vector2(delta[theta.offset(s)], delta[theta.offset(s) + 1]);
  }
}

}  // namespace sigmad
