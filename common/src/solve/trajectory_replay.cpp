#include "sigmad/solve/trajectory_replay.h"

#include <chrono>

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
  for (std::size_t t = 0; t < steps; ++t) {
    const std::span<const Factor> step = trajectory.StepFactors(t);
    factors.assign(step.begin(), step.end());
    if (model) {
      for (Factor& f : factors) model->Apply(f);
    }
    new_values.Clear();
    new_values.Insert(t, PredictPose(step, t, t > 0 ? &previous : nullptr));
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
}

}  // namespace sigmad
