// The learning methods (PROTOCOL.md): learn.gradient and learn.start on
// the sessions' streams, the job.* methods on the jobs learn.start queues
// (get, wait, resume, cancel, list, subscribe), and model.get, a job's
// learned model or a session's. The engine runs on the job pool, never on
// the caller's thread.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "methods/service_state.h"

namespace sigmad::server {

class LearningMethods {
 public:
  explicit LearningMethods(ServiceState& state) : state_(state) {}

  void LearnGradient(const nlohmann::json& params, Responder r);
  void LearnStart(const nlohmann::json& params, Responder r);
  void JobGet(const nlohmann::json& params, Responder r);
  void JobWait(const nlohmann::json& params, Responder r);
  void JobResume(const nlohmann::json& params, Responder r);
  void JobCancel(const nlohmann::json& params, Responder r);
  void JobList(const nlohmann::json& params, Responder r);
  void JobSubscribe(const nlohmann::json& params,
                    const std::shared_ptr<ConnectionState>& connection,
                    Responder r);
  void ModelGet(const nlohmann::json& params, Responder r);

 private:
  // The sessions a selection names (its tag's, or its ids'); `path` names
  // it in errors. Throws.
  std::vector<std::shared_ptr<Session>> Select(const Selection& selection,
                                               const std::string& path);
  // Copies the sessions' streams, each on its queue (a fixed-lag
  // session's from its log), then calls done with them in selection order
  // on the last queue to finish; or, when one cannot be had, answers r
  // with that error instead.
  void Gather(std::vector<std::shared_ptr<Session>> sessions, Responder r,
              std::function<void(std::vector<Trajectory>)> done);

  ServiceState& state_;
};

}  // namespace sigmad::server
