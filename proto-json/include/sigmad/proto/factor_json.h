// JSON forms of poses and factors, shared by the dataset file (DATASET.md)
// and the protocol (PROTOCOL.md):
//   pose   [x, y, theta]
//   factor {"type": "odom", "keys": [i, j], "z": [x, y, theta],
//           "sigmas"?: [σ1, σ2, σ3]}   (gps_xy: "z": [x, y], 2 sigmas)
//          {"type": "range", "keys": [i], "beacon": id, "z": r}  (1 sigma)
//          {"type": "heading", "keys": [i], "z": θ}             (1 sigma)
//   any of them with "features"?: {"hdop": 1.3, "dt": 0.2}, what the
//   factor carries for a feature model to read (FactorFeatures).
// In an se3 space (space.h):
//   pose3  [x, y, z, qw, qx, qy, qz] (Hamilton, qw first; |q| within 1e-6
//          of 1, then normalized)
//   factor odom3, between3 (2 keys), gps3, prior3 (1 key): "z": pose3,
//          6 sigmas (x, y, z, rx, ry, rz: ρ then φ); gps_xyz: "z": [x, y,
//          z], 3 sigmas; altitude: "z": h, 1 sigma; gravity: "z": [ux, uy,
//          uz] (non-zero, kept normalized), 2 sigmas; range: as in 2D, to
//          a beacon declared [x, y, z].
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "sigmad/error.h"
#include "sigmad/graph/beacons.h"
#include "sigmad/graph/factor.h"
#include "sigmad/graph/observation_model.h"
#include "sigmad/lie/se2.h"
#include "sigmad/lie/se3.h"
#include "sigmad/proto/space.h"

namespace sigmad {

// A JSON value that does not have the expected shape. path() is its JSON
// path ("trajectories[2].steps[5].factors[0].z", "" for the document
// itself) and reason() what is wrong; what() is "<path>: <reason>" with "$"
// for an empty path.
class JsonFieldError : public InvalidArgumentError {
 public:
  JsonFieldError(std::string path, std::string reason);
  const std::string& path() const { return path_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string path_;
  std::string reason_;
};

nlohmann::json PoseToJson(const SE2& pose);
// An array of 3 finite numbers; θ is kept so that the pose writes back the
// same θ. Throws JsonFieldError naming `path`.
SE2 PoseFromJson(const nlohmann::json& j, const std::string& path);
// The pose PoseFromJson reads from [x, y, theta] (finite numbers), bit for
// bit: its rotation is one whose angle() is theta where one lies within a
// few ulps of (cos θ, sin θ).
SE2 PoseFromXyTheta(double x, double y, double theta);

// [x, y, z, qw, qx, qy, qz] with the canonical quaternion (qw >= 0).
nlohmann::json PoseToJson(const SE3& pose);
// The 7 numbers of a pose3 as given (finite, |q| within 1e-6 of 1), and
// the pose they make (SE3::FromVector). Throw JsonFieldError naming `path`.
Vector7 Pose3NumbersFromJson(const nlohmann::json& j, const std::string& path);
SE3 Pose3FromJson(const nlohmann::json& j, const std::string& path);

// The factor's own "sigmas" are written unless `model`, evaluated at the
// factor (its features included), gives the same ones; "features" only
// when the factor carries some.
nlohmann::json FactorToJson(const Factor& factor,
                            const ObservationModel& model);

struct FactorFromJsonResult {
  Factor factor;
  bool has_sigmas = false;  // the JSON gave "sigmas"
};

// Validates strictly (known fields only, type, key count, finite numbers,
// positive sigmas, distinct keys, a range's beacon among `beacons`, at most
// kMaxFactorFeatures features with valid names and finite values).
// Without "sigmas" the factor takes the model's sigmas for its type, with
// its bias, scale and kernel, evaluated at its features (a feature the
// model reads and the factor lacks is an error at "<path>.features"); with
// `model` null it keeps unit sigmas of its dimension (has_sigmas false says
// so) and with `model` lacking the type it is an error. With `beacons` null
// a range keeps its beacon id and a zero position for the caller to
// resolve (always so in an se3 space). `space` picks the types taken (see
// the top of this file; se2: today's types, a 3D one refused as not on the
// wire; se3: the 3D types and range, an SE(2) one refused by name). Throws
// JsonFieldError naming the bad field.
FactorFromJsonResult FactorFromJson(const nlohmann::json& j,
                                    const std::string& path,
                                    const ObservationModel* model,
                                    const Beacons* beacons = nullptr,
                                    Space space = Space::kSe2);

}  // namespace sigmad
