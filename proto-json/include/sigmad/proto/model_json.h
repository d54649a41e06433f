// JSON forms of an observation model, and the learned-model file that
// `sigmactl learn --out` writes and `sigmactl eval --model` reads:
//   {"format": "sigmad.model", "version": 1, "method": "fd",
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
// as the array (version 1), else as an object with its corrections.
nlohmann::json ObservationModelToJson(const ObservationModel& model);
// Reads either form. Throws ParseError(source, 0, "<path>: ...") on unknown
// types or fields, wrong lengths, non-finite or non-positive sigmas, a
// correction the type does not take.
ObservationModel ObservationModelFromJson(const nlohmann::json& j,
                                          const std::string& source);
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
