#include "sigmad/proto/dataset_json.h"

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <numbers>
#include <string_view>
#include <utility>
#include <vector>

#include "sigmad/data/nav2d.h"
#include "sigmad/error.h"
#include "sigmad/graph/factor.h"
#include "sigmad/graph/factor_type.h"
#include "sigmad/graph/noise_model.h"
#include "sigmad/lie/se2.h"

namespace sigmad {
namespace {

using nlohmann::json;

// ---------------------------------------------------------------- writing

json PoseToJson(const SE2& pose) { return {pose.x(), pose.y(), pose.theta()}; }

json SigmasToJson(const DiagonalNoise& noise) {
  json sigmas = json::array();
  for (int i = 0; i < noise.dim(); ++i) sigmas.push_back(noise.sigmas()[i]);
  return sigmas;
}

// The generator object's fields (json objects write their keys sorted).
constexpr std::array<std::pair<const char*, double Nav2dMisspecification::*>, 4>
    kGeneratorFields = {{
        {"gps_correlation", &Nav2dMisspecification::gps_correlation},
        {"odom_scale_bias", &Nav2dMisspecification::odom_scale_bias},
        {"odom_heading_drift", &Nav2dMisspecification::odom_heading_drift},
        {"gps_outlier_dof", &Nav2dMisspecification::gps_outlier_dof},
    }};

// The fields that are not zero (none: an empty object, not written).
json GeneratorToJson(const Nav2dMisspecification& m) {
  if (std::string problem = ValidateNav2dMisspecification(m);
      !problem.empty()) {
    throw InvalidArgumentError("cannot write the generator settings: " +
                               problem);
  }
  json out = json::object();
  for (const auto& [name, field] : kGeneratorFields) {
    if (m.*field != 0.0) out[name] = m.*field;
  }
  return out;
}

bool SameNoise(const DiagonalNoise& a, const DiagonalNoise& b) {
  return a.dim() == b.dim() && a.sigmas() == b.sigmas();
}

json FactorToJson(const Factor& factor, const ObservationModel& model) {
  json out = json::object();
  out["type"] = std::string(FactorTypeName(factor.type));
  json keys = json::array();
  for (int i = 0; i < factor.arity(); ++i) keys.push_back(factor.keys[i]);
  out["keys"] = std::move(keys);
  if (factor.type == FactorType::kGpsXy) {
    out["z"] = {factor.z_xy.x(), factor.z_xy.y()};
  } else {
    out["z"] = PoseToJson(factor.z);
  }
  // A factor carries its own sigmas only where the model does not give them.
  if (!model.Has(factor.type) ||
      !SameNoise(model.Get(factor.type), factor.noise)) {
    out["sigmas"] = SigmasToJson(factor.noise);
  }
  return out;
}

// ---------------------------------------------------------------- reading

// Reads one document, naming in each error the JSON path of the bad value.
class Reader {
 public:
  explicit Reader(const std::string& source) : source_(source) {}

  [[noreturn]] void Fail(const std::string& path,
                         const std::string& what) const {
    throw ParseError(source_, 0, (path.empty() ? "$" : path) + ": " + what);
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

  ObservationModel Model(const json& j, const std::string& path) const {
    if (!j.is_object()) Fail(path, "expected an object, got " + Describe(j));
    ObservationModel model;
    for (const auto& [key, value] : j.items()) {
      const std::optional<FactorType> type = ParseFactorType(key);
      const std::string field = Field(path, key);
      if (!type) Fail(field, "unknown factor type; " + KnownTypes());
      model.Set(*type, Sigmas(value, field, FactorDim(*type)));
    }
    return model;
  }

  Nav2dMisspecification Generator(const json& j,
                                  const std::string& path) const {
    ExpectObject(j, path,
                 {"gps_correlation", "odom_scale_bias", "odom_heading_drift",
                  "gps_outlier_dof"});
    Nav2dMisspecification m;
    for (const auto& [name, field] : kGeneratorFields) {
      if (const json* value = Optional(j, name)) {
        m.*field = Number(*value, Field(path, name));
      }
    }
    if (std::string problem = ValidateNav2dMisspecification(m);
        !problem.empty()) {
      Fail(path, problem);
    }
    return m;
  }

  Factor ReadFactor(const json& j, const std::string& path,
                    const ObservationModel& model) const {
    ExpectObject(j, path, {"type", "keys", "z", "sigmas"});
    const std::string type_path = Field(path, "type");
    const std::string name = String(Required(j, path, "type"), type_path);
    const std::optional<FactorType> type = ParseFactorType(name);
    if (!type) {
      Fail(type_path, "unknown factor type \"" + name + "\"; " + KnownTypes());
    }
    const int arity = FactorArity(*type);
    const int dim = FactorDim(*type);

    const std::string keys_path = Field(path, "keys");
    const json& keys_json = Array(Required(j, path, "keys"), keys_path);
    if (keys_json.size() != static_cast<std::size_t>(arity)) {
      Fail(keys_path, "a factor of type " + name + " has " +
                          std::to_string(arity) +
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

    DiagonalNoise noise;
    if (const json* sigmas = Optional(j, "sigmas")) {
      noise = Sigmas(*sigmas, Field(path, "sigmas"), dim);
    } else if (model.Has(*type)) {
      noise = model.Get(*type);
    } else {
      Fail(path, "no \"sigmas\", and the model has none for " + name);
    }

    try {
      switch (*type) {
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
      }
    } catch (const InvalidArgumentError& e) {
      Fail(path, e.what());
    }
    Fail(type_path, "unhandled factor type \"" + name + "\"");
  }

  Trajectory ReadTrajectory(const json& j, const std::string& path,
                            const ObservationModel& model) const {
    ExpectObject(j, path, {"name", "ground_truth", "steps"});
    Trajectory trajectory;
    if (const json* name = Optional(j, "name")) {
      trajectory.name = String(*name, Field(path, "name"));
    }
    const std::string steps_path = Field(path, "steps");
    const json& steps = Array(Required(j, path, "steps"), steps_path);
    std::vector<Factor> factors;
    for (std::size_t t = 0; t < steps.size(); ++t) {
      const std::string step_path = Index(steps_path, t);
      const json& step = steps[t];
      ExpectObject(step, step_path, {"pose", "factors"});
      const std::string pose_path = Field(step_path, "pose");
      const std::uint64_t pose =
          Unsigned(Required(step, step_path, "pose"), pose_path);
      if (pose != t) {
        Fail(pose_path, "step " + std::to_string(t) + " must add pose " +
                            std::to_string(t) + ", got " +
                            std::to_string(pose));
      }
      const std::string factors_path = Field(step_path, "factors");
      const json& factors_json =
          Array(Required(step, step_path, "factors"), factors_path);
      factors.clear();
      for (std::size_t i = 0; i < factors_json.size(); ++i) {
        factors.push_back(
            ReadFactor(factors_json[i], Index(factors_path, i), model));
      }
      try {
        trajectory.AddStep(factors);
      } catch (const InvalidArgumentError& e) {
        Fail(step_path, e.what());
      }
    }
    if (const json* gt = Optional(j, "ground_truth")) {
      const std::string gt_path = Field(path, "ground_truth");
      Array(*gt, gt_path);
      if (gt->size() != steps.size()) {
        Fail(gt_path, "has " + std::to_string(gt->size()) + " poses for " +
                          std::to_string(steps.size()) +
                          " steps; give one pose per step or none");
      }
      trajectory.ground_truth.reserve(gt->size());
      for (std::size_t t = 0; t < gt->size(); ++t) {
        trajectory.ground_truth.push_back(Pose((*gt)[t], Index(gt_path, t)));
      }
    }
    return trajectory;
  }

  Dataset ReadDataset(const json& j) const {
    ExpectObject(j, "",
                 {"format", "version", "preset", "seed", "model", "generator",
                  "trajectories"});
    const json& format = Required(j, "", "format");
    if (!format.is_string() || format.get<std::string>() != kDatasetFormat) {
      Fail("format", std::string("expected \"") + kDatasetFormat + "\", got " +
                         Describe(format));
    }
    const json& version = Required(j, "", "version");
    if (!version.is_number_integer() ||
        version.get<std::int64_t>() != kDatasetVersion) {
      Fail("version", "this reader reads version " +
                          std::to_string(kDatasetVersion) + ", got " +
                          Describe(version));
    }
    Dataset dataset;
    if (const json* preset = Optional(j, "preset")) {
      dataset.preset = String(*preset, "preset");
    }
    if (const json* seed = Optional(j, "seed")) {
      dataset.seed = Unsigned(*seed, "seed");
    }
    if (const json* model = Optional(j, "model")) {
      dataset.generating_model = Model(*model, "model");
    }
    if (const json* generator = Optional(j, "generator")) {
      dataset.misspecification = Generator(*generator, "generator");
    }
    const json& trajectories =
        Array(Required(j, "", "trajectories"), "trajectories");
    dataset.trajectories.reserve(trajectories.size());
    for (std::size_t k = 0; k < trajectories.size(); ++k) {
      dataset.trajectories.push_back(ReadTrajectory(
          trajectories[k], Index("trajectories", k), dataset.generating_model));
    }
    return dataset;
  }

 private:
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

  static std::string KnownTypes() {
    std::string known = "known types:";
    for (FactorType type : kAllFactorTypes) {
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

  const std::string& source_;
};

// Rejects nesting deeper than kDatasetMaxDepth before the parser sees it
// (nlohmann's values recurse when copied, dumped and destroyed).
void CheckDepth(const std::string& text, const std::string& path) {
  int depth = 0;
  bool in_string = false;
  bool escaped = false;
  int line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kDatasetMaxDepth) {
        throw ParseError(path, line,
                         "JSON nested deeper than " +
                             std::to_string(kDatasetMaxDepth) +
                             " levels at byte " + std::to_string(i));
      }
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

// "[json.exception.parse_error.101] parse error at line 3, column 4: what"
// → "what"; the line goes into the ParseError.
std::string ParseErrorReason(const std::string& what) {
  std::string_view reason = what;
  if (const auto end = reason.find("] "); end != std::string_view::npos) {
    reason.remove_prefix(end + 2);
  }
  if (reason.starts_with("parse error")) {
    if (const auto colon = reason.find(": "); colon != std::string_view::npos) {
      reason.remove_prefix(colon + 2);
    }
  }
  return std::string(reason);
}

std::string Dump(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::strict);
}

}  // namespace

json DatasetToJson(const Dataset& dataset) {
  json model = json::object();
  for (FactorType type : kAllFactorTypes) {
    if (dataset.generating_model.Has(type)) {
      model[std::string(FactorTypeName(type))] =
          SigmasToJson(dataset.generating_model.Get(type));
    }
  }
  json trajectories = json::array();
  for (const Trajectory& trajectory : dataset.trajectories) {
    json out = json::object();
    out["name"] = trajectory.name;
    if (!trajectory.ground_truth.empty()) {
      if (trajectory.ground_truth.size() != trajectory.num_steps()) {
        throw InvalidArgumentError(
            "trajectory '" + trajectory.name + "' has " +
            std::to_string(trajectory.ground_truth.size()) +
            " ground-truth poses for " +
            std::to_string(trajectory.num_steps()) + " steps");
      }
      json gt = json::array();
      for (const SE2& pose : trajectory.ground_truth) {
        gt.push_back(PoseToJson(pose));
      }
      out["ground_truth"] = std::move(gt);
    }
    json steps = json::array();
    for (std::size_t t = 0; t < trajectory.num_steps(); ++t) {
      json factors = json::array();
      for (const Factor& factor : trajectory.StepFactors(t)) {
        factors.push_back(FactorToJson(factor, dataset.generating_model));
      }
      steps.push_back({{"pose", t}, {"factors", std::move(factors)}});
    }
    out["steps"] = std::move(steps);
    trajectories.push_back(std::move(out));
  }
  json out = {
      {"format", kDatasetFormat},  {"version", kDatasetVersion},
      {"preset", dataset.preset},  {"seed", dataset.seed},
      {"model", std::move(model)}, {"trajectories", std::move(trajectories)}};
  // Only misspecified data has it, so other files read as before.
  if (json generator = GeneratorToJson(dataset.misspecification);
      !generator.empty()) {
    out["generator"] = std::move(generator);
  }
  return out;
}

Dataset DatasetFromJson(const json& document, const std::string& source) {
  return Reader(source).ReadDataset(document);
}

void WriteDatasetFile(const Dataset& dataset, const std::string& path) {
  const json j = DatasetToJson(dataset);
  // The header fields in the documented order, then one trajectory a line.
  std::string text;
  try {
    text = "{\"format\":" + Dump(j["format"]) +
           ",\"version\":" + Dump(j["version"]) +
           ",\"preset\":" + Dump(j["preset"]) + ",\"seed\":" + Dump(j["seed"]) +
           ",\"model\":" + Dump(j["model"]);
    if (j.contains("generator")) {
      text += ",\"generator\":" + Dump(j["generator"]);
    }
    text += ",\"trajectories\":[";
    const json& trajectories = j["trajectories"];
    for (std::size_t k = 0; k < trajectories.size(); ++k) {
      const json& t = trajectories[k];
      text += k == 0 ? "\n" : ",\n";
      text += "{\"name\":" + Dump(t["name"]);
      if (t.contains("ground_truth")) {
        text += ",\"ground_truth\":" + Dump(t["ground_truth"]);
      }
      text += ",\"steps\":" + Dump(t["steps"]) + "}";
    }
    text += trajectories.empty() ? "]}\n" : "\n]}\n";
  } catch (const json::type_error& e) {
    throw InvalidArgumentError("cannot write dataset '" + path +
                               "': a string is not valid UTF-8 (" + e.what() +
                               ")");
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    throw IoError("cannot open '" + path +
                  "' for writing: " + std::strerror(errno));
  }
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.flush();
  if (!out) {
    throw IoError("cannot write '" + path + "': " + std::strerror(errno));
  }
}

Dataset ReadDatasetFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw IoError("cannot open dataset '" + path +
                  "': " + std::strerror(errno));
  }
  std::string text{std::istreambuf_iterator<char>(in),
                   std::istreambuf_iterator<char>()};
  if (in.bad()) {
    throw IoError("cannot read dataset '" + path +
                  "': " + std::strerror(errno));
  }
  CheckDepth(text, path);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    const std::size_t end = std::min<std::size_t>(e.byte, text.size());
    const int line =
        1 + static_cast<int>(std::count(
                text.begin(), text.begin() + static_cast<std::ptrdiff_t>(end),
                '\n'));
    throw ParseError(path, line,
                     "invalid JSON at byte " + std::to_string(e.byte) + ": " +
                         ParseErrorReason(e.what()));
  }
  return DatasetFromJson(j, path);
}

}  // namespace sigmad
