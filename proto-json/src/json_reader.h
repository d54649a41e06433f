// Internal: reading JSON values strictly, naming in each error the JSON path
// of the bad value (shared by the dataset reader and the protocol messages).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "model_quantities.h"
#include "sigmad/error.h"
#include "sigmad/graph/beacons.h"
#include "sigmad/graph/factor.h"
#include "sigmad/graph/factor_features.h"
#include "sigmad/graph/factor_type.h"
#include "sigmad/graph/feature.h"
#include "sigmad/graph/noise_model.h"
#include "sigmad/graph/observation_model.h"
#include "sigmad/lie/se2.h"
#include "sigmad/lie/se3.h"
#include "sigmad/proto/factor_json.h"
#include "sigmad/proto/space.h"

namespace sigmad::proto_internal {

using nlohmann::json;

// Every check throws JsonFieldError(path, what). The space decides which
// factor types ReadFactor takes (an se2 reader the SE(2) ones and range, an
// se3 reader the SE(3) ones and range) and the form of their poses.
class JsonReader {
 public:
  // A quaternion's norm may differ from 1 by at most this much.
  static constexpr double kUnitTolerance = 1e-6;

  // `holder` names what the values belong to in messages ("session",
  // "dataset").
  explicit JsonReader(Space space = Space::kSe2,
                      std::string_view holder = "session")
      : space_(space), holder_(holder) {}
  Space space() const { return space_; }

  [[noreturn]] static void Fail(const std::string& path,
                                const std::string& what) {
    throw JsonFieldError(path, what);
  }

  static std::string Field(const std::string& path, std::string_view key) {
    return path.empty() ? std::string(key) : path + "." + std::string(key);
  }
  static std::string Index(const std::string& path, std::size_t i) {
    return path + "[" + std::to_string(i) + "]";
  }

  // An object holding only the given fields.
  void ExpectObject(const json& j, const std::string& path,
                    std::initializer_list<std::string_view> fields) const {
    if (!j.is_object()) Fail(path, "expected an object, got " + Describe(j));
    for (const auto& [key, value] : j.items()) {
      if (std::find(fields.begin(), fields.end(), key) == fields.end()) {
        std::string known;
        for (std::string_view f : fields) {
          known += known.empty() ? "" : ", ";
          known += f;
        }
        Fail(Field(path, key), "unknown field (known fields: " + known + ")");
      }
    }
  }

  const json& Required(const json& object, const std::string& path,
                       const char* key) const {
    const auto it = object.find(key);
    if (it == object.end()) {
      Fail(path, std::string("missing field \"") + key + "\"");
    }
    return *it;
  }

  static const json* Optional(const json& object, const char* key) {
    const auto it = object.find(key);
    return it == object.end() ? nullptr : &*it;
  }

  std::string String(const json& j, const std::string& path) const {
    if (!j.is_string()) Fail(path, "expected a string, got " + Describe(j));
    return j.get<std::string>();
  }

  std::uint64_t Unsigned(const json& j, const std::string& path) const {
    // Parsed text holds non-negative integers as unsigned, values built in
    // code may hold them as signed.
    if (j.is_number_unsigned()) return j.get<std::uint64_t>();
    if (j.is_number_integer() && j.get<std::int64_t>() >= 0) {
      return static_cast<std::uint64_t>(j.get<std::int64_t>());
    }
    Fail(path, "expected a non-negative integer, got " + Describe(j));
  }

  const json& Array(const json& j, const std::string& path) const {
    if (!j.is_array()) Fail(path, "expected an array, got " + Describe(j));
    return j;
  }

  double Number(const json& j, const std::string& path) const {
    if (!j.is_number()) Fail(path, "expected a number, got " + Describe(j));
    const double value = j.get<double>();
    if (!std::isfinite(value)) {
      Fail(path, "expected a finite number, got " + Describe(j));
    }
    return value;
  }

  // An array of exactly n finite numbers.
  Eigen::VectorXd Numbers(const json& j, const std::string& path, int n) const {
    const std::string expected =
        "expected an array of " + std::to_string(n) + " numbers";
    if (!j.is_array()) Fail(path, expected + ", got " + Describe(j));
    if (j.size() != static_cast<std::size_t>(n)) {
      Fail(path, expected + ", got " + std::to_string(j.size()) + " elements");
    }
    Eigen::VectorXd values(n);
    for (int i = 0; i < n; ++i) {
      values[i] = Number(j[static_cast<std::size_t>(i)], Index(path, i));
    }
    return values;
  }

  DiagonalNoise Sigmas(const json& j, const std::string& path, int n) const {
    const Eigen::VectorXd sigmas = Numbers(j, path, n);
    for (int i = 0; i < n; ++i) {
      if (sigmas[i] <= 0.0) {
        Fail(Index(path, i), "a sigma must be > 0, got " +
                                 j[static_cast<std::size_t>(i)].dump());
      }
    }
    return DiagonalNoise(sigmas);
  }

  SE2 Pose(const json& j, const std::string& path) const {
    const Eigen::VectorXd v = Numbers(j, path, 3);
    return SE2(Vector2(v[0], v[1]), RotationWithAngle(v[2]));
  }

  // [x, y, z, qw, qx, qy, qz] as given, its quaternion within
  // kUnitTolerance of unit length (SE3::FromVector normalizes it).
  Vector7 Pose3Numbers(const json& j, const std::string& path) const {
    const Vector7 v = Numbers(j, path, 7);
    const double norm = v.tail<4>().norm();
    if (!(std::abs(norm - 1.0) <= kUnitTolerance)) {
      char text[32];
      std::snprintf(text, sizeof(text), "%.10g", norm);
      Fail(path, std::string("a quaternion must have unit length within "
                             "1e-6 (|q| = ") +
                     text + ")");
    }
    return v;
  }
  SE3 Pose3(const json& j, const std::string& path) const {
    return SE3::FromVector(Pose3Numbers(j, path));
  }

  // {"odom": [σ...], "range": {"sigma": [σ], "bias": β, "robust":
  // {"kernel": "huber", "c": 1.3}}, ...}: a type's sigmas alone as an
  // array (the version-1 form), or an object with its sigmas and, where the
  // type takes them, "bias", "scale", "robust" and "features" (a feature
  // model's weights; "formulas" beside them is ignored).
  ObservationModel Model(const json& j, const std::string& path) const {
    if (!j.is_object()) Fail(path, "expected an object, got " + Describe(j));
    ObservationModel model;
    for (const auto& [key, value] : j.items()) {
      const std::optional<FactorType> type = ParseFactorType(key);
      const std::string field = Field(path, key);
      if (!type) Fail(field, "unknown factor type; " + KnownTypes());
      if (space_ == Space::kSe3 && !InSe3(*type)) Fail(field, NotSe3(*type));
      if (!value.is_object()) {
        model.Set(*type, Sigmas(value, field, FactorDim(*type)));
        continue;
      }
      TypeModelInto(value, field, *type, model);
    }
    return model;
  }

  void TypeModelInto(const json& j, const std::string& path, FactorType type,
                     ObservationModel& model) const {
    ExpectObject(j, path,
                 {"sigma", "bias", "scale", "robust", "features", "formulas"});
    model.Set(type, Sigmas(Required(j, path, "sigma"), Field(path, "sigma"),
                           FactorDim(type)));
    const std::string name(FactorTypeName(type));
    if (const json* bias = Optional(j, "bias")) {
      const std::string at = Field(path, "bias");
      if (!FactorTakesBias(type)) Fail(at, name + " takes no bias");
      if (FactorBiasDim(type) == 2) {  // bearing_range: [β_b, β_r]
        const Eigen::VectorXd b = Numbers(*bias, at, 2);
        model.SetBias(type, b[0], 0);
        model.SetBias(type, b[1], 1);
      } else {
        model.SetBias(type, Number(*bias, at));
      }
    }
    if (const json* scale = Optional(j, "scale")) {
      const std::string at = Field(path, "scale");
      if (!FactorTakesScale(type)) Fail(at, name + " takes no scale");
      const double value = Number(*scale, at);
      if (value <= 0.0) Fail(at, "a scale must be > 0, got " + scale->dump());
      model.SetScale(type, value);
    }
    if (const json* robust = Optional(j, "robust")) {
      model.SetRobust(type, Robust(*robust, Field(path, "robust")));
    }
    // "formulas" is what "features" says, written for people: not read.
    if (const json* features = Optional(j, "features")) {
      FeaturesInto(*features, Field(path, "features"), type, model);
    }
  }

  // {"x": {"dist": 1.0, "turn": 4.0}, "bias": {"range": 0.01}}: by
  // quantity (model_quantities.h), each feature's weight.
  void FeaturesInto(const json& j, const std::string& path, FactorType type,
                    ObservationModel& model) const {
    if (!j.is_object()) Fail(path, "expected an object, got " + Describe(j));
    const std::string name(FactorTypeName(type));
    for (const auto& [key, terms] : j.items()) {
      const std::string at = Field(path, key);
      const std::optional<ModelQuantity> slot = ParseQuantityKey(type, key);
      if (!slot) {
        Fail(at, "unknown quantity of " + name +
                     " (known: " + KnownQuantityKeys(type) + ")");
      }
      if (slot->quantity == Quantity::kRobust &&
          !model.Robust(type).enabled()) {
        Fail(at, "the " + name + " model has no robust kernel to weight");
      }
      if (!terms.is_object()) {
        Fail(at,
             "expected an object of feature weights, got " + Describe(terms));
      }
      for (const auto& [feature_name, weight] : terms.items()) {
        TermInto(feature_name, weight, Field(at, feature_name), type, *slot,
                 model);
      }
    }
  }

  void TermInto(const std::string& feature_name, const json& weight,
                const std::string& path, FactorType type, ModelQuantity slot,
                ObservationModel& model) const {
    std::optional<Feature> feature;
    try {
      feature = Feature::Parse(feature_name);
    } catch (const InvalidArgumentError& e) {
      Fail(path, e.what());
    }
    if (std::string problem = feature->CheckType(type); !problem.empty()) {
      Fail(path, problem);
    }
    for (const FeatureWeight& term :
         model.Features(type, slot.quantity, slot.component)) {
      if (term.feature == *feature) {
        Fail(path, "names feature " + feature->name() + " a second time");
      }
    }
    const double w = Number(weight, path);
    try {
      model.SetFeatureWeight(type, slot.quantity, slot.component, *feature, w);
    } catch (const InvalidArgumentError& e) {
      Fail(path, e.what());
    }
  }

  // {"kernel": "huber" | "cauchy" | "tukey" | "none", "c": c > 0}.
  RobustKernel Robust(const json& j, const std::string& path) const {
    ExpectObject(j, path, {"kernel", "c"});
    const std::string kernel_path = Field(path, "kernel");
    const std::string name = String(Required(j, path, "kernel"), kernel_path);
    const std::optional<RobustKind> kind = ParseRobustKind(name);
    if (!kind) {
      Fail(kernel_path, "unknown kernel \"" + name +
                            "\" (known: none, huber, cauchy, tukey)");
    }
    if (*kind == RobustKind::kNone) return RobustKernel::None();
    const std::string c_path = Field(path, "c");
    const double c = Number(Required(j, path, "c"), c_path);
    if (c <= 0.0)
      Fail(c_path, "a kernel threshold must be > 0, got " + j["c"].dump());
    return RobustKernel::Make(*kind, c);
  }

  // [{"id": 0, "position": [x, y]}, ...], ids distinct.
  Beacons ReadBeacons(const json& j, const std::string& path) const {
    return ReadBeaconsOf<Beacons>(j, path);
  }
  // [{"id": 0, "position": [x, y, z]}, ...], ids distinct (an se3 session's).
  Beacons3 ReadBeacons3(const json& j, const std::string& path) const {
    return ReadBeaconsOf<Beacons3>(j, path);
  }

  // Beacons or Beacons3: positions of as many numbers as theirs.
  template <typename Positions>
  Positions ReadBeaconsOf(const json& j, const std::string& path) const {
    using Position = typename Positions::mapped_type;
    Positions beacons;
    const json& list = Array(j, path);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string at = Index(path, i);
      ExpectObject(list[i], at, {"id", "position"});
      const std::string id_path = Field(at, "id");
      const std::int32_t id = BeaconId(Required(list[i], at, "id"), id_path);
      const Position p =
          Numbers(Required(list[i], at, "position"), Field(at, "position"),
                  Position::RowsAtCompileTime);
      if (!beacons.emplace(id, p).second) {
        Fail(id_path, "beacon " + std::to_string(id) + " is declared twice");
      }
    }
    return beacons;
  }

  std::int32_t BeaconId(const json& j, const std::string& path) const {
    const std::uint64_t id = Unsigned(j, path);
    if (id > static_cast<std::uint64_t>(INT32_MAX)) {
      Fail(path, "a beacon id must be at most 2147483647");
    }
    return static_cast<std::int32_t>(id);
  }

  // See FactorFromJson (factor_json.h).
  FactorFromJsonResult ReadFactor(const json& j, const std::string& path,
                                  const ObservationModel* model,
                                  const Beacons* beacons = nullptr) const {
    ExpectObject(j, path,
                 {"type", "keys", "z", "sigmas", "beacon", "features"});
    const std::string type_path = Field(path, "type");
    const std::string name = String(Required(j, path, "type"), type_path);
    const std::optional<FactorType> type = ParseFactorType(name);
    if (!type) {
      Fail(type_path, "unknown factor type \"" + name + "\"; " + KnownTypes());
    }
    if (space_ == Space::kSe3 && !InSe3(*type)) Fail(type_path, NotSe3(*type));
    if (space_ == Space::kSe2 && FactorIs3d(*type)) {
      Fail(type_path, NotSe2(*type));
    }
    const json* beacon = Optional(j, "beacon");
    if (beacon != nullptr && *type != FactorType::kRange &&
        *type != FactorType::kBearingRange) {
      Fail(Field(path, "beacon"),
           "only a range or bearing_range factor names a beacon");
    }
    // A bearing_range to a beacon is unary, to another pose binary.
    const bool to_beacon = *type == FactorType::kBearingRange && beacon;
    const int arity = to_beacon ? 1 : FactorArity(*type);
    const int dim = FactorDim(*type);

    const std::string keys_path = Field(path, "keys");
    const json& keys_json = Array(Required(j, path, "keys"), keys_path);
    if (keys_json.size() != static_cast<std::size_t>(arity)) {
      Fail(keys_path,
           *type == FactorType::kBearingRange
               ? "a bearing_range factor has 1 key with \"beacon\" (to a "
                 "surveyed landmark) and 2 without (pose to pose), got " +
                     std::to_string(keys_json.size())
               : "a factor of type " + name + " has " + std::to_string(arity) +
                     (arity == 1 ? " key" : " keys") + ", got " +
                     std::to_string(keys_json.size()));
    }
    std::array<Key, 2> keys = {0, 0};
    for (int i = 0; i < arity; ++i) {
      keys[i] =
          Unsigned(keys_json[static_cast<std::size_t>(i)], Index(keys_path, i));
    }

    const std::string z_path = Field(path, "z");
    const json& z_json = Required(j, path, "z");

    DiagonalNoise noise = DiagonalNoise::Isotropic(dim, 1.0);
    const json* sigmas = Optional(j, "sigmas");
    if (sigmas != nullptr) {
      noise = Sigmas(*sigmas, Field(path, "sigmas"), dim);
    } else if (model != nullptr && model->Has(*type)) {
      noise = model->Get(*type);
    } else if (model != nullptr) {
      Fail(path, "no \"sigmas\", and the model has none for " + name);
    }
    const bool has_sigmas = sigmas != nullptr;

    FactorFromJsonResult out;
    try {
      out = {space_ == Space::kSe3
                 ? MakeFactor3(*type, keys, z_json, z_path, beacon, path, noise)
                 : MakeFactor(*type, keys, z_json, z_path, beacon, path,
                              beacons, noise),
             has_sigmas};
    } catch (const JsonFieldError&) {
      throw;
    } catch (const InvalidArgumentError& e) {
      Fail(path, e.what());
    }
    const std::string features_path = Field(path, "features");
    if (const json* features = Optional(j, "features")) {
      out.factor.features = Features(*features, features_path);
    }
    // The model's corrections (bias, scale, kernel) come with its sigmas,
    // all evaluated at the factor's features.
    if (!has_sigmas && model != nullptr) {
      try {
        model->Apply(out.factor);
      } catch (const InvalidArgumentError& e) {
        Fail(features_path, e.what());
      }
    }
    return out;
  }

  // {"hdop": 1.3, "dt": 0.2}: at most kMaxFactorFeatures names of
  // FactorFeatures::ValidateName, each a finite number.
  FactorFeatures Features(const json& j, const std::string& path) const {
    if (!j.is_object()) Fail(path, "expected an object, got " + Describe(j));
    if (j.size() > static_cast<std::size_t>(kMaxFactorFeatures)) {
      Fail(path, "a factor carries at most " +
                     std::to_string(kMaxFactorFeatures) + " features, got " +
                     std::to_string(j.size()));
    }
    FactorFeatures out;
    for (const auto& [name, value] : j.items()) {
      const std::string at = Field(path, name);
      if (std::string problem = FactorFeatures::ValidateName(name);
          !problem.empty()) {
        Fail(at, problem);
      }
      const double number = Number(value, at);
      try {
        out.Set(name, number);
      } catch (const InvalidArgumentError& e) {  // a robot id that is not one
        Fail(at, e.what());
      }
    }
    return out;
  }

  Factor MakeFactor(FactorType type, const std::array<Key, 2>& keys,
                    const json& z_json, const std::string& z_path,
                    const json* beacon, const std::string& path,
                    const Beacons* beacons, const DiagonalNoise& noise) const {
    switch (type) {
      case FactorType::kBearingRange:
        return BearingRange(keys, z_json, z_path, beacon, path, beacons, noise);
      case FactorType::kOdom:
        return Factor::Odom(keys[0], keys[1], Pose(z_json, z_path), noise);
      case FactorType::kBetween:
        return Factor::Between(keys[0], keys[1], Pose(z_json, z_path), noise);
      case FactorType::kGps:
        return Factor::Gps(keys[0], Pose(z_json, z_path), noise);
      case FactorType::kPrior:
        return Factor::Prior(keys[0], Pose(z_json, z_path), noise);
      case FactorType::kGpsXy: {
        const Eigen::VectorXd z = Numbers(z_json, z_path, 2);
        return Factor::GpsXy(keys[0], Vector2(z[0], z[1]), noise);
      }
      case FactorType::kHeading:
        return Factor::Heading(keys[0], Number(z_json, z_path), noise);
      case FactorType::kRange: {
        const double range = Number(z_json, z_path);
        if (range < 0.0) Fail(z_path, "a range must be >= 0");
        if (beacon == nullptr) Fail(path, "missing field \"beacon\"");
        const auto [id, xy] = BeaconAt(*beacon, Field(path, "beacon"), beacons);
        return Factor::Range(keys[0], id, xy, range, noise);
      }
      default:  // FactorIs3d
        Fail(Field(path, "type"), NotSe2(type));
    }
    Fail(path, "unhandled factor type");
  }

  // The types an se3 reader takes: those on SE(3) poses, and range.
  static bool InSe3(FactorType type) {
    return FactorIs3d(type) || type == FactorType::kRange;
  }

  // Why an se2 reader refuses an SE(3) type.
  std::string NotSe2(FactorType type) const {
    const std::string holder(holder_);
    return std::string(FactorTypeName(type)) +
           " measures SE(3) poses; this is an se2 " + holder + ": " +
           (holder == "dataset" ? "give the file" : "create the session with") +
           " \"space\": \"se3\"";
  }

  // Why an se3 reader refuses an SE(2) type.
  std::string NotSe3(FactorType type) const {
    const std::string name(FactorTypeName(type));
    constexpr std::pair<FactorType, const char*> kCounterparts[] = {
        {FactorType::kOdom, "odom3"},
        {FactorType::kBetween, "between3"},
        {FactorType::kGps, "gps3"},
        {FactorType::kPrior, "prior3"},
        {FactorType::kGpsXy, "gps_xyz"}};
    const char* counterpart = nullptr;
    for (const auto& [of, is] : kCounterparts) {
      if (of == type) counterpart = is;
    }
    const std::string what =
        name + " measures SE(2) poses; this is an se3 " + std::string(holder_);
    return counterpart ? what + ": use " + counterpart
                       : what + " (" + KnownTypes() + ")";
  }

  // The factors of an se3 reader (InSe3).
  Factor MakeFactor3(FactorType type, const std::array<Key, 2>& keys,
                     const json& z_json, const std::string& z_path,
                     const json* beacon, const std::string& path,
                     const DiagonalNoise& noise) const {
    switch (type) {
      case FactorType::kOdom3:
        return Factor::Odom3(keys[0], keys[1], Pose3(z_json, z_path), noise);
      case FactorType::kBetween3:
        return Factor::Between3(keys[0], keys[1], Pose3(z_json, z_path), noise);
      case FactorType::kGps3:
        return Factor::Gps3(keys[0], Pose3(z_json, z_path), noise);
      case FactorType::kPrior3:
        return Factor::Prior3(keys[0], Pose3(z_json, z_path), noise);
      case FactorType::kGpsXyz:
        return Factor::GpsXyz(keys[0], Numbers(z_json, z_path, 3), noise);
      case FactorType::kAltitude:
        return Factor::Altitude(keys[0], Number(z_json, z_path), noise);
      case FactorType::kGravity: {
        const Vector3 up = Numbers(z_json, z_path, 3);
        if (up.norm() == 0.0) {
          Fail(z_path, "the measured up direction must be non-zero");
        }
        return Factor::Gravity(keys[0], up, noise);
      }
      case FactorType::kRange: {
        const double range = Number(z_json, z_path);
        if (range < 0.0) Fail(z_path, "a range must be >= 0");
        if (beacon == nullptr) Fail(path, "missing field \"beacon\"");
        // The session resolves the beacon's position (Beacons3).
        const std::int32_t id = BeaconId(*beacon, Field(path, "beacon"));
        return Factor::Range3(keys[0], id, Vector3::Zero(), range, noise);
      }
      default:
        Fail(Field(path, "type"), NotSe3(type));
    }
  }

  // z = [bearing, range]: to a beacon (unary) with "beacon", else from
  // pose keys[0] to pose keys[1] (the wire names poses only: 2D point
  // variables are not on it yet).
  Factor BearingRange(const std::array<Key, 2>& keys, const json& z_json,
                      const std::string& z_path, const json* beacon,
                      const std::string& path, const Beacons* beacons,
                      const DiagonalNoise& noise) const {
    const Eigen::VectorXd z = Numbers(z_json, z_path, 2);
    if (z[1] < 0.0) Fail(Index(z_path, 1), "a range must be >= 0");
    if (beacon == nullptr) {
      return Factor::BearingRange(keys[0], keys[1], z[0], z[1], noise);
    }
    const auto [id, xy] = BeaconAt(*beacon, Field(path, "beacon"), beacons);
    return Factor::BearingRangeToBeacon(keys[0], id, xy, z[0], z[1], noise);
  }

  // A beacon id and its position, looked up in `beacons`; with none given
  // the id is kept and its position left (0, 0) for the caller to resolve
  // (a session's beacons).
  std::pair<std::int32_t, Vector2> BeaconAt(const json& beacon,
                                            const std::string& beacon_path,
                                            const Beacons* beacons) const {
    const std::uint64_t id = Unsigned(beacon, beacon_path);
    if (id > static_cast<std::uint64_t>(INT32_MAX)) {
      Fail(beacon_path, "a beacon id must be at most 2147483647");
    }
    const auto id32 = static_cast<std::int32_t>(id);
    if (beacons == nullptr) return {id32, Vector2::Zero()};
    const auto it = beacons->find(id32);
    if (it == beacons->end()) {
      Fail(beacon_path, "unknown beacon " + std::to_string(id) +
                            " (declare it in \"beacons\" first)");
    }
    return {id32, it->second};
  }

  // A short description of a value for messages: its type, and the value
  // itself when that is short.
  static std::string Describe(const json& j) {
    if (j.is_number_float() && !std::isfinite(j.get<double>())) {
      return std::isnan(j.get<double>()) ? "NaN" : "an infinity";
    }
    if (j.is_object() || j.is_array()) {
      return std::string(j.is_object() ? "an object" : "an array") +
             (j.empty() ? " (empty)" : "");
    }
    std::string text = j.dump(-1, ' ', false, json::error_handler_t::replace);
    if (text.size() > 40) text = text.substr(0, 37) + "...";
    return std::string(j.type_name()) + " " + text;
  }

  // The types this reader takes, for messages.
  std::string KnownTypes() const {
    std::string known = "known types:";
    for (FactorType type : kAllFactorTypes) {
      // An se2 reader: 3D types are not on its wire.
      if (space_ == Space::kSe3 ? !InSe3(type) : FactorIs3d(type)) continue;
      known += " ";
      known += FactorTypeName(type);
    }
    return known;
  }

  // SO2(θ) stores (cos θ, sin θ), whose atan2 is not always θ again (it is
  // an ulp off for about 4% of doubles). A unit vector a few ulps away from
  // (cos θ, sin θ) whose angle is exactly θ is then used, so that the pose
  // writes back the θ it was read with; the nearest such one is taken.
  static SO2 RotationWithAngle(double theta) {
    const SO2 rotation(theta);
    if (rotation.angle() == theta || std::abs(theta) > std::numbers::pi) {
      return rotation;
    }
    constexpr int kReach = 3;  // ulps; enough for every angle tried
    for (int distance = 1; distance <= 2 * kReach; ++distance) {
      for (int dc = -kReach; dc <= kReach; ++dc) {
        const int ds_abs = distance - std::abs(dc);
        if (ds_abs < 0 || ds_abs > kReach) continue;
        for (int ds : {-ds_abs, ds_abs}) {
          const SO2 nearby =
              SO2::FromCosSin(Ulps(rotation.c(), dc), Ulps(rotation.s(), ds));
          if (nearby.angle() == theta) return nearby;
          if (ds == 0) break;
        }
      }
    }
    return rotation;
  }

  // x moved by n ulps (down for n < 0).
  static double Ulps(double x, int n) {
    const double toward = n < 0 ? -std::numeric_limits<double>::infinity()
                                : std::numeric_limits<double>::infinity();
    for (int i = 0; i < std::abs(n); ++i) x = std::nextafter(x, toward);
    return x;
  }

 private:
  Space space_;
  std::string_view holder_;
};

}  // namespace sigmad::proto_internal
