#include "sigmad/proto/model_json.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "sigmad/error.h"

namespace sigmad {

using nlohmann::json;

json ObservationModelToJson(const ObservationModel& model) {
  json out = json::object();
  for (FactorType type : kAllFactorTypes) {
    if (!model.Has(type)) continue;
    const Eigen::VectorXd sigmas = model.Get(type).SigmasVector();
    out[std::string(FactorTypeName(type))] =
        std::vector<double>(sigmas.data(), sigmas.data() + sigmas.size());
  }
  return out;
}

ObservationModel ObservationModelFromJson(const json& j,
                                          const std::string& source) {
  if (!j.is_object()) {
    throw ParseError(source, 0, "a model must be an object of sigmas by type");
  }
  ObservationModel model;
  for (const auto& [name, value] : j.items()) {
    const auto type = ParseFactorType(name);
    if (!type) {
      throw ParseError(source, 0,
                       name +
                           ": unknown factor type (known: odom, between, "
                           "gps, gps_xy, prior)");
    }
    if (!value.is_array() ||
        static_cast<int>(value.size()) != FactorDim(*type)) {
      throw ParseError(
          source, 0,
          name + ": expected " + std::to_string(FactorDim(*type)) + " sigmas");
    }
    Eigen::VectorXd sigmas(value.size());
    for (std::size_t i = 0; i < value.size(); ++i) {
      if (!value[i].is_number()) {
        throw ParseError(source, 0, name + ": sigmas must be numbers");
      }
      sigmas[static_cast<Eigen::Index>(i)] = value[i].get<double>();
    }
    if (std::string problem = DiagonalNoise::Validate(sigmas);
        !problem.empty()) {
      throw ParseError(source, 0, name + ": " + problem);
    }
    model.Set(*type, DiagonalNoise(sigmas));
  }
  return model;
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
  const json j = {{"format", kModelFormat},
                  {"version", 1},
                  {"method", file.method},
                  {"sigmas", ObservationModelToJson(file.sigmas)},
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
