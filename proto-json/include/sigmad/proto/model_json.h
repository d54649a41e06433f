// JSON forms of an observation model, and the learned-model file that
// `sigmactl learn --out` writes and `sigmactl eval --model` reads:
//   {"format": "sigmad.model", "version": 1 | 2 | 3, "method": "fd",
//    "sigmas": {"odom": [σx, σy, σθ], "gps": [...]},
//    "rescaled": {...}, "scale": c}
// "sigmas" is the model as learned; "rescaled" the same times the
// maximum-likelihood common factor c (the tracking loss fixes ratios only).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "sigmad/graph/observation_model.h"

namespace sigmad {

inline constexpr const char* kModelFormat = "sigmad.model";

// {"odom": [σ...], "range": {"sigma": [σ], "bias": β, "robust": {"kernel":
// "huber", "c": c}}}, types in FactorType order: a type with sigmas alone
// as the array (version 1), else as an object with its corrections
// (version 2) and, for a feature model (DESIGN.md §4b), its weights by
// quantity and, for people, each quantity's formula (version 3):
//   "odom": {"sigma": [0.02, 0.02, 0.01],
//            "features": {"x": {"dist": 1, "turn": 4}},
//            "formulas": {"x": "σ_x = 0.02 · exp(1 · dist + 4 · turn)",
//                         "y": "σ_y = 0.02", "theta": "σ_θ = 0.01"}}
// The keys of "features" and "formulas" are the sigma components'
// (FactorComponentName), "bias", "scale" and "robust"; a quantity's terms
// are written by feature name.
nlohmann::json ObservationModelToJson(const ObservationModel& model);
// Reads every form; "formulas" is ignored. A quantity's terms are taken in
// the order of their names. Throws ParseError(source, 0, "<path>: ...") on
// unknown types, fields or quantities, wrong lengths, non-finite or
// non-positive sigmas, non-finite weights, a correction or a feature the
// type does not take (Feature::CheckType), a threshold's weight without a
// kernel.
ObservationModel ObservationModelFromJson(const nlohmann::json& j,
                                          const std::string& source);
// The oldest model-file version that has every form a model's JSON uses: 1
// (arrays only), 2 (a type as an object), 3 (a type with "features").
int ModelJsonVersion(const nlohmann::json& model);
// Covariances Σ = diag(σ²) as matrices, {"odom": [[...],[...],[...]], ...}.
nlohmann::json CovariancesToJson(const ObservationModel& model);

struct ModelFile {
  std::string method;
  ObservationModel sigmas;
  ObservationModel rescaled;
  double scale = 1.0;
};

void WriteModelFile(const ModelFile& file, const std::string& path);
// Throws IoError / ParseError. A file without "rescaled" reads it as
// "sigmas" with scale 1.
ModelFile ReadModelFile(const std::string& path);

}  // namespace sigmad
