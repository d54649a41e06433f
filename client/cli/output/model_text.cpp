#include "cli/output/model_text.h"

#include <vector>

#include "cli/daemon/connection.h"
#include "sigmad/graph/model_formula.h"
#include "sigmad/graph/observation_model.h"
#include "sigmad/proto/model_json.h"

namespace sigmad::cli {
namespace {

using nlohmann::json;

constexpr int kPrecision = 4;  // as Human() writes numbers
constexpr std::size_t kTypeWidth = 9;

std::string Padded(std::string text, std::size_t width) {
  if (text.size() < width) text.append(width - text.size(), ' ');
  return text;
}

// The type's lines: its name, then each quantity's formula (or, without
// features, its numbers as Human() writes them).
std::vector<std::string> TypeLines(const ObservationModel& model,
                                   FactorType type, const json& value) {
  std::vector<std::string> lines;
  if (!model.HasFeatures(type)) {
    lines.push_back(Human(value));
    return lines;
  }
  for (ModelQuantity q : TypeQuantities(model, type)) {
    lines.push_back(
        QuantityFormula(model, type, q.quantity, q.component, kPrecision));
  }
  return lines;
}

}  // namespace

bool HasFeatureModel(const json& model) {
  if (!model.is_object()) return false;
  for (const auto& [type, value] : model.items()) {
    if (value.is_object() && value.contains("features")) return true;
  }
  return false;
}

std::string ModelText(const std::string& label, const json& model) {
  std::string out = label;
  if (!HasFeatureModel(model)) {
    for (const auto& [type, value] : model.items()) {
      out += "  " + type + " " + Human(value);
    }
    return out + "\n";
  }
  const ObservationModel parsed = ObservationModelFromJson(model, "model");
  const std::string indent(label.size(), ' ');
  bool first = true;
  for (const auto& [name, value] : model.items()) {
    const std::vector<std::string> lines =
        TypeLines(parsed, *ParseFactorType(name), value);
    for (std::size_t i = 0; i < lines.size(); ++i) {
      out += first ? "" : indent;
      out += "  " + Padded(i == 0 ? name : "", kTypeWidth) + lines[i] + "\n";
      first = false;
    }
  }
  return out;
}

}  // namespace sigmad::cli
