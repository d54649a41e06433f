// The JSON Schemas under proto-json/schema/ and the examples of PROTOCOL.md:
// every schema is JSON of draft 2020-12, and every example request's params
// pass a small structural check against its method's schema (type,
// required, properties, additionalProperties, propertyNames, items, enum,
// bounds, pattern, oneOf, $ref) and the C++ params parser of the method.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "sigmad/proto/messages.h"

#ifndef SIGMAD_PROTO_DIR
#error "SIGMAD_PROTO_DIR must name the proto-json source directory"
#endif

namespace sigmad {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const fs::path kProtoDir = SIGMAD_PROTO_DIR;

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Schemas by file name.
std::map<std::string, json> LoadSchemas() {
  std::map<std::string, json> schemas;
  for (const auto& entry : fs::directory_iterator(kProtoDir / "schema")) {
    if (entry.path().extension() != ".json") continue;
    schemas[entry.path().filename().string()] =
        json::parse(ReadText(entry.path()));
  }
  return schemas;
}

class MiniValidator {
 public:
  explicit MiniValidator(const std::map<std::string, json>& schemas)
      : schemas_(schemas) {}

  // "" when `value` passes `schema` (of file `file`), else the first problem.
  std::string Check(const json& value, const json& schema,
                    const std::string& file, const std::string& path) const {
    if (schema.contains("$ref")) {
      const std::string ref = schema["$ref"];
      const auto hash = ref.find('#');
      const std::string target = hash == 0 ? file : ref.substr(0, hash);
      const auto it = schemas_.find(target);
      if (it == schemas_.end()) return path + ": unknown $ref " + ref;
      const json::json_pointer pointer(ref.substr(hash + 1));
      if (!it->second.contains(pointer)) return path + ": dangling " + ref;
      if (std::string e = Check(value, it->second[pointer], target, path);
          !e.empty()) {
        return e;
      }
    }
    if (schema.contains("type") && !HasType(value, schema["type"])) {
      return path + ": expected type " + schema["type"].dump();
    }
    if (schema.contains("enum")) {
      bool found = false;
      for (const json& option : schema["enum"]) found |= option == value;
      if (!found) return path + ": not one of " + schema["enum"].dump();
    }
    if (value.is_number()) {
      const double x = value.get<double>();
      if (schema.contains("minimum") && x < schema["minimum"].get<double>()) {
        return path + ": below minimum";
      }
      if (schema.contains("maximum") && x > schema["maximum"].get<double>()) {
        return path + ": above maximum";
      }
      if (schema.contains("exclusiveMinimum") &&
          x <= schema["exclusiveMinimum"].get<double>()) {
        return path + ": not above exclusiveMinimum";
      }
    }
    if (value.is_string() && schema.contains("minLength") &&
        value.get<std::string>().size() < schema["minLength"].get<size_t>()) {
      return path + ": too short";
    }
    if (value.is_string() && schema.contains("pattern") &&
        !std::regex_search(value.get<std::string>(),
                           std::regex(schema["pattern"].get<std::string>()))) {
      return path + ": does not match " + schema["pattern"].dump();
    }
    if (value.is_array()) {
      if (schema.contains("minItems") &&
          value.size() < schema["minItems"].get<size_t>()) {
        return path + ": too few items";
      }
      if (schema.contains("maxItems") &&
          value.size() > schema["maxItems"].get<size_t>()) {
        return path + ": too many items";
      }
      if (schema.contains("items")) {
        for (std::size_t i = 0; i < value.size(); ++i) {
          if (std::string e = Check(value[i], schema["items"], file,
                                    path + "[" + std::to_string(i) + "]");
              !e.empty()) {
            return e;
          }
        }
      }
    }
    if (value.is_object()) {
      if (std::string e = CheckObject(value, schema, file, path); !e.empty()) {
        return e;
      }
    }
    if (schema.contains("oneOf")) {
      int passing = 0;
      for (const json& option : schema["oneOf"]) {
        passing += Check(value, option, file, path).empty() ? 1 : 0;
      }
      if (passing != 1) {
        return path + ": " + std::to_string(passing) + " oneOf options pass";
      }
    }
    return "";
  }

  // The object keywords: required, min/maxProperties, propertyNames,
  // properties, additionalProperties (false or a schema).
  std::string CheckObject(const json& value, const json& schema,
                          const std::string& file,
                          const std::string& path) const {
    for (const json& key : schema.value("required", json::array())) {
      if (!value.contains(key.get<std::string>())) {
        return path + ": missing required " + key.dump();
      }
    }
    if (schema.contains("minProperties") &&
        value.size() < schema["minProperties"].get<size_t>()) {
      return path + ": too few properties";
    }
    if (schema.contains("maxProperties") &&
        value.size() > schema["maxProperties"].get<size_t>()) {
      return path + ": too many properties";
    }
    const json properties = schema.value("properties", json::object());
    const json additional = schema.value("additionalProperties", json(true));
    for (const auto& [key, item] : value.items()) {
      if (schema.contains("propertyNames")) {
        if (std::string e = Check(json(key), schema["propertyNames"], file,
                                  path + " name " + key);
            !e.empty()) {
          return e;
        }
      }
      if (properties.contains(key)) {
        if (std::string e =
                Check(item, properties[key], file, path + "." + key);
            !e.empty()) {
          return e;
        }
      } else if (additional == false) {
        return path + ": property " + key + " not allowed";
      } else if (additional.is_object()) {
        if (std::string e = Check(item, additional, file, path + "." + key);
            !e.empty()) {
          return e;
        }
      }
    }
    return "";
  }

 private:
  static bool HasType(const json& value, const json& type) {
    if (type.is_array()) {
      for (const json& t : type) {
        if (HasType(value, t)) return true;
      }
      return false;
    }
    const std::string name = type;
    if (name == "object") return value.is_object();
    if (name == "array") return value.is_array();
    if (name == "string") return value.is_string();
    if (name == "number") return value.is_number();
    if (name == "integer") return value.is_number_integer();
    if (name == "boolean") return value.is_boolean();
    if (name == "null") return value.is_null();
    return false;
  }

  const std::map<std::string, json>& schemas_;
};

// The request and response lines of PROTOCOL.md's "## Methods" section.
void ExampleLines(std::vector<json>* requests, std::vector<json>* responses) {
  std::istringstream text(ReadText(kProtoDir / "PROTOCOL.md"));
  std::string line;
  bool in_methods = false;
  while (std::getline(text, line)) {
    if (line.starts_with("## ")) in_methods = line == "## Methods";
    if (!in_methods) continue;
    const std::string request_mark = "→ ";
    const std::string response_mark = "← ";
    if (line.starts_with(request_mark)) {
      requests->push_back(json::parse(line.substr(request_mark.size())));
    } else if (line.starts_with(response_mark)) {
      responses->push_back(json::parse(line.substr(response_mark.size())));
    }
  }
}

const std::map<std::string, std::function<void(const json&)>>& Parsers() {
  static const auto* parsers =
      new std::map<std::string, std::function<void(const json&)>>{
          {"hello", [](const json& p) { ParseHelloParams(p); }},
          {"session.create",
           [](const json& p) { ParseSessionCreateParams(p); }},
          {"session.update",
           [](const json& p) { ParseSessionUpdateParams(p); }},
          {"session.estimate",
           [](const json& p) { ParseSessionEstimateParams(p); }},
          {"session.marginal",
           [](const json& p) { ParseSessionMarginalParams(p); }},
          {"session.info", [](const json& p) { ParseSessionParams(p); }},
          {"session.list", [](const json& p) { ParseSessionListParams(p); }},
          {"session.set_model",
           [](const json& p) { ParseSessionSetModelParams(p); }},
          {"session.close", [](const json& p) { ParseSessionParams(p); }},
          {"learn.gradient",
           [](const json& p) { ParseLearnGradientParams(p); }},
          {"learn.start", [](const json& p) { ParseLearnStartParams(p); }},
          {"job.get", [](const json& p) { ParseJobParams(p); }},
          {"job.wait", [](const json& p) { ParseJobParams(p); }},
          {"job.cancel", [](const json& p) { ParseJobParams(p); }},
          {"job.resume", [](const json& p) { ParseJobParams(p); }},
          {"job.list", [](const json& p) { ParseEmptyParams(p); }},
          {"job.subscribe", [](const json& p) { ParseJobParams(p); }},
          {"model.get", [](const json& p) { ParseModelGetParams(p); }},
          {"server.stats", [](const json& p) { ParseEmptyParams(p); }},
          {"server.shutdown", [](const json& p) { ParseEmptyParams(p); }},
      };
  return *parsers;
}

TEST(SchemaTest, EverySchemaIsDraft202012) {
  const auto schemas = LoadSchemas();
  ASSERT_TRUE(schemas.contains("defs.schema.json"));
  for (const auto& [name, schema] : schemas) {
    EXPECT_EQ(schema.at("$schema"),
              "https://json-schema.org/draft/2020-12/schema")
        << name;
  }
  for (const auto& [method, parse] : Parsers()) {
    EXPECT_TRUE(schemas.contains(method + ".params.schema.json")) << method;
  }
}

TEST(SchemaTest, ProtocolExamplesMatchSchemasAndParsers) {
  const auto schemas = LoadSchemas();
  const MiniValidator validator(schemas);
  std::vector<json> requests;
  std::vector<json> responses;
  ExampleLines(&requests, &responses);
  // The examples' se3 sessions, read in their space.
  std::set<std::string> se3;
  for (const json& response : responses) {
    const json result = response.value("result", json());
    if (result.is_object() && result.value("space", "") == "se3") {
      se3.insert(result.at("session").get<std::string>());
    }
  }
  std::map<std::string, int> seen;
  for (const json& request : requests) {
    const std::string method = request.at("method");
    ++seen[method];
    EXPECT_EQ(request.at("jsonrpc"), "2.0");
    const json params = request.value("params", json::object());
    const std::string file = method + ".params.schema.json";
    ASSERT_TRUE(schemas.contains(file)) << method;
    EXPECT_EQ(validator.Check(params, schemas.at(file), file, "params"), "")
        << method;
    ASSERT_TRUE(Parsers().contains(method)) << method;
    if (method == "session.update" &&
        se3.contains(params.value("session", ""))) {
      // Read in its space; an example of bad input fails as its reply says.
      std::string expected;
      for (const json& response : responses) {
        if (response.value("id", json()) == request.at("id") &&
            response.contains("error")) {
          expected = response["error"].at("message");
        }
      }
      std::string failure;
      try {
        ParseSessionUpdateParams(params, Space::kSe3);
      } catch (const RpcError& e) {
        failure = e.what();
      }
      EXPECT_EQ(failure, expected) << request.dump();
      continue;
    }
    EXPECT_NO_THROW(Parsers().at(method)(params)) << method;
  }
  for (const auto& [method, parse] : Parsers()) {
    EXPECT_GE(seen[method], 1) << "an example of " << method;
  }
  for (const json& response : responses) {
    EXPECT_EQ(response.at("jsonrpc"), "2.0");
    if (response.contains("error")) {  // as the daemon sends one
      const json& error = response["error"];
      EXPECT_TRUE(error.at("code").is_number_integer()) << response.dump();
      const std::string message = error.at("message");
      if (error["code"] == -32602) {
        const std::string field = error.at("data").at("field");
        EXPECT_EQ(message.rfind(field + ": ", 0), 0u) << response.dump();
      }
      continue;
    }
    EXPECT_TRUE(response.contains("result") || response.contains("method"))
        << response.dump();
  }
}

TEST(SchemaTest, ValidatorCatchesBadParams) {
  const auto schemas = LoadSchemas();
  const MiniValidator validator(schemas);
  const std::string file = "session.update.params.schema.json";
  const json& schema = schemas.at(file);
  EXPECT_EQ(validator.Check({{"session", "s"}}, schema, file, "params"), "");
  EXPECT_NE(validator.Check(json::object(), schema, file, "params"), "");
  EXPECT_NE(validator.Check(
                {{"session", "s"}, {"poses", {{{"key", 0}, {"guess", {1}}}}}},
                schema, file, "params"),
            "");
  EXPECT_NE(
      validator.Check({{"session", "s"}, {"x", 1}}, schema, file, "params"),
      "");
  // session.marginal: one key or a list, not both, not neither; the
  // parser agrees.
  const std::string marginal = "session.marginal.params.schema.json";
  for (const json& params :
       {json{{"session", "s"}},
        json{{"session", "s"}, {"key", 1}, {"keys", {1}}}}) {
    EXPECT_NE(validator.Check(params, schemas.at(marginal), marginal, "params"),
              "")
        << params.dump();
    EXPECT_ANY_THROW(ParseSessionMarginalParams(params)) << params.dump();
  }
  EXPECT_EQ(validator.Check({{"session", "s"}, {"keys", {0, 2}}},
                            schemas.at(marginal), marginal, "params"),
            "");
  // Factor features: at most 4, named as FactorFeatures names them,
  // numbers; a feature model's quantities and feature names.
  const json gps = {{"type", "gps"}, {"keys", {0}}, {"z", {0, 0, 0}}};
  const auto update = [&](const json& features) {
    json factor = gps;
    factor["features"] = features;
    return json{{"session", "s"}, {"factors", {factor}}};
  };
  EXPECT_EQ(validator.Check(update({{"hdop", 1.3}, {"dt", 0.2}}), schema, file,
                            "params"),
            "");
  for (const json& bad :
       {json{{"HDOP", 1}}, json{{"hdop", "1"}},
        json{{"a", 1}, {"b", 1}, {"c", 1}, {"d", 1}, {"e", 1}}}) {
    EXPECT_NE(validator.Check(update(bad), schema, file, "params"), "")
        << bad.dump();
  }
  const std::string create = "session.create.params.schema.json";
  const auto with = [&](const json& features) {
    return json{
        {"model", {{"range", {{"sigma", {0.3}}, {"features", features}}}}}};
  };
  EXPECT_EQ(validator.Check(with({{"sigma", {{"beacon:2", 0.4}}},
                                  {"bias", {{"range", 0.01}}}}),
                            schemas.at(create), create, "params"),
            "");
  for (const json& bad :
       {json{{"offset", {{"range", 1}}}}, json{{"sigma", {{"Range", 1}}}},
        json{{"sigma", {{"range", "1"}}}}}) {
    EXPECT_NE(validator.Check(with(bad), schemas.at(create), create, "params"),
              "")
        << bad.dump();
  }
  const std::string start = "learn.start.params.schema.json";
  EXPECT_NE(validator.Check({{"train", {{"tag", "t"}, {"sessions", {"s"}}}},
                             {"method", "fd"}},
                            schemas.at(start), start, "params"),
            "");
}

}  // namespace
}  // namespace sigmad
