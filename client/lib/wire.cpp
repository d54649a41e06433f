#include "lib/wire.h"

#include <sstream>

namespace sigmad::client {

using nlohmann::json;

json PoseToWire(const SE2& pose) { return {pose.x(), pose.y(), pose.theta()}; }

json FactorToWire(const Factor& factor, const ObservationModel& model) {
  json out = {{"type", std::string(FactorTypeName(factor.type))}};
  if (factor.arity() == 2) {
    out["keys"] = {factor.keys[0], factor.keys[1]};
  } else {
    out["keys"] = {factor.keys[0]};
  }
  if (factor.type == FactorType::kGpsXy) {
    out["z"] = {factor.z_xy.x(), factor.z_xy.y()};
  } else {
    out["z"] = PoseToWire(factor.z);
  }
  const bool same =
      model.Has(factor.type) &&
      model.Get(factor.type).SigmasVector() == factor.noise.SigmasVector();
  if (!same) {
    json sigmas = json::array();
    for (double s : factor.noise.SigmasVector()) sigmas.push_back(s);
    out["sigmas"] = std::move(sigmas);
  }
  return out;
}

json StepUpdateParams(const std::string& session, const Trajectory& trajectory,
                      std::size_t t, const ObservationModel& model) {
  json pose = {{"key", t}};
  if (trajectory.has_ground_truth()) {
    pose["gt"] = PoseToWire(trajectory.ground_truth[t]);
  }
  json factors = json::array();
  for (const Factor& factor : trajectory.StepFactors(t)) {
    factors.push_back(FactorToWire(factor, model));
  }
  return {{"session", session},
          {"poses", json::array({std::move(pose)})},
          {"factors", std::move(factors)}};
}

json OnesModel(const std::vector<std::string>& types) {
  json model = json::object();
  for (const std::string& type : types) {
    model[type] = type == "gps_xy" ? json({1.0, 1.0}) : json({1.0, 1.0, 1.0});
  }
  return model;
}

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

}  // namespace sigmad::client
