// A model's JSON (PROTOCOL.md's Model) as `sigmactl model`, `gradient` and
// `learn --addr` print it for people: a plain model on one line, as
//   sigmas       odom (0.1 0.1 0.1)  gps (1 1 0.1)
// a type with a bias, scale or robust kernel as `learn` prints it,
//   learned      odom (0.05 0.01 0.1)  range (1.2, bias 2.8, tukey 15)
// and a feature model (a type with "features") one quantity a line, as its
// formula with 4 significant digits (model_formula.h), types without
// features as their numbers; types in the JSON's order:
//   sigmas       odom     σ_x = 0.02 · exp(1 · dist + 4 · turn)
//                         σ_y = 0.02
//                         σ_θ = 0.01
//                range    (0.3)
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "sigmad/graph/observation_model.h"

namespace sigmad::cli {

// A model as `learn` prints it: each type it has, in FactorType order, as
// its sigmas (in Eigen's aligned columns) with its bias, scale and robust
// kernel, if any:
//   odom (0.05 0.01  0.1)  range (100, bias 2.8, tukey 15)
// (4 significant digits; feature terms are not shown).
std::string SigmasText(const ObservationModel& model);

// What `model` declares besides sigmas, which a start from every sigma 1
// leaves out: "range bias, range tukey kernel, odom feature terms"; empty
// if nothing.
std::string BeyondSigmas(const ObservationModel& model);

// Whether a type of the model's JSON has "features".
bool HasFeatureModel(const nlohmann::json& model);

// The lines, each ending in "\n", the first starting with `label`.
// Throws ParseError if a feature model's JSON is not a valid Model.
std::string ModelText(const std::string& label, const nlohmann::json& model);

}  // namespace sigmad::cli
