// A model's JSON (PROTOCOL.md's Model) as `sigmactl model`, `gradient` and
// `learn --addr` print it for people: a plain model on one line, as
//   sigmas       odom (0.1 0.1 0.1)  gps (1 1 0.1)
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

namespace sigmad::cli {

// Whether a type of the model's JSON has "features".
bool HasFeatureModel(const nlohmann::json& model);

// The lines, each ending in "\n", the first starting with `label`.
// Throws ParseError if a feature model's JSON is not a valid Model.
std::string ModelText(const std::string& label, const nlohmann::json& model);

}  // namespace sigmad::cli
