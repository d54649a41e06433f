#include "feature_check.h"

#include "sigmad/error.h"

namespace sigmad::server {
namespace {

std::string InSession(const Trajectory& run) {
  return " (session \"" + run.name + "\")";
}

void CheckModel(const Trajectory& run, const ObservationModel& model,
                const std::string& path) {
  for (const Factor& factor : run.factors()) {
    if (!model.HasFeatures(factor.type)) continue;
    Factor evaluated = factor;
    try {
      model.Apply(evaluated);
    } catch (const InvalidArgumentError& e) {
      throw InvalidArgumentError(path + ": " + e.what() + InSession(run));
    }
  }
}

void CheckWeights(const Trajectory& run, const ModelParameters& parameters,
                  const std::string& path) {
  for (int k = 0; k < parameters.size(); ++k) {
    const ParameterEntry& entry = parameters.entry(k);
    if (!entry.feature) continue;
    for (const Factor& factor : run.factors()) {
      if (factor.type != entry.type) continue;
      try {
        entry.feature->Evaluate(factor);
      } catch (const InvalidArgumentError& e) {
        throw InvalidArgumentError(path + ": " + parameters.Name(k) + ": " +
                                   e.what() + InSession(run));
      }
    }
  }
}

}  // namespace

void CheckFeaturesCarried(std::span<const Trajectory> runs,
                          const ObservationModel& model,
                          const ModelParameters& parameters,
                          const std::string& model_path,
                          const std::string& learn_path) {
  for (const Trajectory& run : runs) {
    CheckModel(run, model, model_path);
    CheckWeights(run, parameters, learn_path);
  }
}

}  // namespace sigmad::server
