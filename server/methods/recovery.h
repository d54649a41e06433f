// A start from the data directory: the stored sessions replayed through the
// update path (in parallel on the compute pool) and the stored jobs
// restored, what cannot be brought back quarantined. Once, before serving.
#pragma once

#include <memory>

#include "methods/service_state.h"

namespace sigmad::server {

class Recovery {
 public:
  explicit Recovery(ServiceState& state) : state_(state) {}

  // Throws IoError when the data directory is unreadable.
  RecoverySummary Run();

 private:
  void RecoverSessions(StoreRecovery& stored, RecoverySummary* summary);
  void RecoverJobs(const StoreRecovery& stored, RecoverySummary* summary);
  // The session of a stored log, before its replay: made from the params
  // of its first record (a create or a snapshot). Throws.
  std::shared_ptr<Session> RestoreSession(const RecoveredSession& log);

  ServiceState& state_;
};

}  // namespace sigmad::server
