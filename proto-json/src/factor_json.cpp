#include "sigmad/proto/factor_json.h"

#include <utility>

#include "json_reader.h"

namespace sigmad {

using nlohmann::json;

JsonFieldError::JsonFieldError(std::string path, std::string reason)
    : InvalidArgumentError((path.empty() ? "$" : path) + ": " + reason),
      path_(std::move(path)),
      reason_(std::move(reason)) {}

namespace {

// Whether the model, evaluated at the factor (its features included),
// gives the factor's sigmas.
bool ModelGivesSigmas(const Factor& factor, const ObservationModel& model) {
  if (!model.Has(factor.type)) return false;
  const DiagonalNoise& noise = factor.noise;
  if (!model.HasFeatures(factor.type)) {
    const DiagonalNoise& plain = model.Get(factor.type);
    return plain.dim() == noise.dim() && plain.sigmas() == noise.sigmas();
  }
  Factor evaluated = factor;
  try {
    model.Apply(evaluated);  // throws if the factor lacks a feature it reads
  } catch (const InvalidArgumentError&) {
    return false;
  }
  return evaluated.noise.dim() == noise.dim() &&
         evaluated.noise.sigmas() == noise.sigmas();
}

}  // namespace

json PoseToJson(const SE2& pose) { return {pose.x(), pose.y(), pose.theta()}; }

SE2 PoseFromJson(const json& j, const std::string& path) {
  return proto_internal::JsonReader().Pose(j, path);
}

SE2 PoseFromXyTheta(double x, double y, double theta) {
  return SE2(Vector2(x, y),
             proto_internal::JsonReader::RotationWithAngle(theta));
}

json PoseToJson(const SE3& pose) {
  const Vector7 v = pose.Vector();
  return {v[0], v[1], v[2], v[3], v[4], v[5], v[6]};
}

Vector7 Pose3NumbersFromJson(const json& j, const std::string& path) {
  return proto_internal::JsonReader(Space::kSe3).Pose3Numbers(j, path);
}

SE3 Pose3FromJson(const json& j, const std::string& path) {
  return SE3::FromVector(Pose3NumbersFromJson(j, path));
}

namespace {

json Point3ToJson(const Vector3& p) { return {p.x(), p.y(), p.z()}; }

}  // namespace

json FactorToJson(const Factor& factor, const ObservationModel& model) {
  json out = json::object();
  out["type"] = std::string(FactorTypeName(factor.type));
  json keys = json::array();
  for (int i = 0; i < factor.arity(); ++i) keys.push_back(factor.keys[i]);
  out["keys"] = std::move(keys);
  switch (factor.type) {
    case FactorType::kGpsXy:
      out["z"] = {factor.z_xy.x(), factor.z_xy.y()};
      break;
    case FactorType::kRange:
      out["beacon"] = factor.beacon;
      out["z"] = factor.z_scalar;
      break;
    case FactorType::kHeading:
      out["z"] = factor.z_scalar;
      break;
    case FactorType::kBearingRange:
      if (factor.ToBeacon()) out["beacon"] = factor.beacon;
      out["z"] = {factor.z_xy.x(), factor.z_xy.y()};
      break;
    case FactorType::kOdom3:
    case FactorType::kBetween3:
    case FactorType::kGps3:
    case FactorType::kPrior3:
      out["z"] = PoseToJson(factor.pose3_z());
      break;
    case FactorType::kGpsXyz:
    case FactorType::kGravity:
      out["z"] = Point3ToJson(factor.point3_z());
      break;
    case FactorType::kAltitude:
      out["z"] = factor.z_scalar;
      break;
    default:
      out["z"] = PoseToJson(factor.z);
  }
  // A factor carries its own sigmas only where the model does not give them.
  if (!ModelGivesSigmas(factor, model)) {
    const DiagonalNoise& noise = factor.noise;
    json sigmas = json::array();
    for (int i = 0; i < noise.dim(); ++i) sigmas.push_back(noise.sigmas()[i]);
    out["sigmas"] = std::move(sigmas);
  }
  if (factor.features.size() > 0) {
    json features = json::object();
    for (int i = 0; i < factor.features.size(); ++i) {
      features[std::string(factor.features.name(i))] = factor.features.value(i);
    }
    out["features"] = std::move(features);
  }
  return out;
}

FactorFromJsonResult FactorFromJson(const json& j, const std::string& path,
                                    const ObservationModel* model,
                                    const Beacons* beacons, Space space) {
  return proto_internal::JsonReader(space).ReadFactor(j, path, model, beacons);
}

}  // namespace sigmad
