// The daemon's own methods (PROTOCOL.md): hello (the token check, the
// limits and capabilities), server.stats (counters, latencies, memory,
// the store's figures) and server.shutdown.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>

#include "methods/service_state.h"

namespace sigmad::server {

class ServerMethods {
 public:
  explicit ServerMethods(ServiceState& state) : state_(state) {}

  void Hello(const nlohmann::json& params,
             const std::shared_ptr<ConnectionState>& connection, Responder r);
  void Stats(const nlohmann::json& params, Responder r);
  void Shutdown(const nlohmann::json& params,
                const std::shared_ptr<ConnectionState>& connection,
                Responder r);

 private:
  nlohmann::json StoreStats() const;

  ServiceState& state_;
};

}  // namespace sigmad::server
