#include "sigmad/proto/model_json.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "json_reader.h"
#include "sigmad/error.h"

namespace sigmad {

using nlohmann::json;

json ObservationModelToJson(const ObservationModel& model) {
  json out = json::object();
  for (FactorType type : kAllFactorTypes) {
    if (!model.Has(type)) continue;
    const Eigen::VectorXd sigmas = model.Get(type).SigmasVector();
    json sigma =
        std::vector<double>(sigmas.data(), sigmas.data() + sigmas.size());
    const std::optional<double> bias = model.Bias(type);
    const std::optional<double> scale = model.Scale(type);
    const RobustKernel& robust = model.Robust(type);
    const std::string name(FactorTypeName(type));
    // The sigmas alone keep the version-1 form, an array.
    if (!bias && !scale && !robust.enabled()) {
      out[name] = std::move(sigma);
      continue;
    }
    json entry = {{"sigma", std::move(sigma)}};
    if (bias) entry["bias"] = *bias;
    if (scale) entry["scale"] = *scale;
    if (robust.enabled()) {
      entry["robust"] = {{"kernel", std::string(RobustKindName(robust.kind))},
                         {"c", robust.c}};
    }
    out[name] = std::move(entry);
  }
  return out;
}

ObservationModel ObservationModelFromJson(const json& j,
                                          const std::string& source) {
  try {
    return proto_internal::JsonReader().Model(j, "");
  } catch (const JsonFieldError& e) {
    throw ParseError(source, 0, e.what());
  }
}

json CovariancesToJson(const ObservationModel& model) {
  json out = json::object();
  for (FactorType type : kAllFactorTypes) {
    if (!model.Has(type)) continue;
    const Eigen::VectorXd s = model.Get(type).SigmasVector();
    json rows = json::array();
    for (Eigen::Index i = 0; i < s.size(); ++i) {
      std::vector<double> row(static_cast<std::size_t>(s.size()), 0.0);
      row[static_cast<std::size_t>(i)] = s[i] * s[i];
      rows.push_back(row);
    }
    out[std::string(FactorTypeName(type))] = rows;
  }
  return out;
}

void WriteModelFile(const ModelFile& file, const std::string& path) {
  const json sigmas = ObservationModelToJson(file.sigmas);
  // Version 2 once a type has more than sigmas (an object); readers of
  // version 1 know only arrays.
  bool corrections = false;
  for (const auto& [type, value] : sigmas.items()) {
    corrections = corrections || value.is_object();
  }
  const json j = {{"format", kModelFormat},
                  {"version", corrections ? 2 : 1},
                  {"method", file.method},
                  {"sigmas", sigmas},
                  {"rescaled", ObservationModelToJson(file.rescaled)},
                  {"scale", file.scale}};
  std::ofstream out(path);
  if (!out) throw IoError("cannot write " + path);
  out << j.dump(2) << "\n";
  if (!out) throw IoError("cannot write " + path);
}

ModelFile ReadModelFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError("cannot open " + path);
  std::stringstream text;
  text << in.rdbuf();
  const json j = json::parse(text.str(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    throw ParseError(path, 0, "not a JSON object");
  }
  if (j.value("format", "") != kModelFormat) {
    throw ParseError(path, 0,
                     "not a model file (\"format\" must be \"sigmad.model\")");
  }
  if (!j.contains("sigmas")) throw ParseError(path, 0, "no \"sigmas\"");
  ModelFile file;
  file.method = j.value("method", "");
  file.sigmas = ObservationModelFromJson(j["sigmas"], path + " sigmas");
  file.rescaled =
      j.contains("rescaled")
          ? ObservationModelFromJson(j["rescaled"], path + " rescaled")
          : file.sigmas;
  file.scale = j.value("scale", 1.0);
  return file;
}

}  // namespace sigmad
