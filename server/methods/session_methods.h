// The session.* methods (PROTOCOL.md): create, update (the strict path and
// the DOM-free fast path of update_frame.h), estimate, marginal, info,
// list, set_model, close. Each runs on its session's queue; a request that
// changes a session is answered once its record is durable, and a long log
// is compacted to a snapshot after it.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "methods/service_state.h"

namespace sigmad::server {

class SessionMethods {
 public:
  explicit SessionMethods(ServiceState& state) : state_(state) {}

  void Create(const nlohmann::json& params, Responder r);
  // The strict path: params from the frame's DOM.
  void Update(const nlohmann::json& params, Responder r);
  // A session.update frame of the common shape read without a DOM
  // (update_frame.h); false, having done nothing, leaves the frame to the
  // strict path. Counted and answered as the strict path does.
  bool FastUpdate(std::string_view frame, int max_depth,
                  std::function<void(std::string)>& send);
  void Estimate(const nlohmann::json& params, Responder r);
  void Marginal(const nlohmann::json& params, Responder r);
  void Info(const nlohmann::json& params, Responder r);
  void List(const nlohmann::json& params, Responder r);
  void SetModel(const nlohmann::json& params, Responder r);
  void Close(const nlohmann::json& params, Responder r);

 private:
  // Both paths of session.update: `record` is what the store keeps of it
  // (empty when nothing is stored).
  void ApplyUpdate(SessionUpdateParams input, std::string record, Responder r);
  // For a request that changes the session: f(session) applies it and
  // returns the result as JSON text, which is sent once `record` is
  // durable. `short_task`: it may run on the calling (I/O) thread when the
  // session is idle.
  template <typename F>
  void OnSessionLogged(const std::string& id, Responder r, std::string record,
                       bool short_task, F f);
  // Throws RpcError when the session could not store an earlier change.
  void RequireWritable(const Session& s) const;
  // Whether a long log is to be replaced by a snapshot. Not a fixed-lag
  // session's: a snapshot holds the whole stream, and it keeps only its
  // window (its log is replayed whole at a restart).
  bool CompactionDue(const Session& s) const;
  // Replaces a long log by a snapshot (on the session's queue).
  void MaybeCompact(Session& s);
  // The create record could not be stored: the session goes again.
  void FailCreate(const Session& session, Responder& r,
                  const std::exception& e);

  ServiceState& state_;
};

}  // namespace sigmad::server
