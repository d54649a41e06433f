// The daemons an online command talks to: --addr or SIGMAD_ADDR, one address
// or a comma-separated list of replicas (a daemon tier, docker/k8s). Ids of
// sessions and jobs are each daemon's own ("s-1" exists on every replica),
// so with several replicas sigmactl writes and reads them qualified,
// "ID@HOST:PORT"; with one address a bare id works as it always did.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "cli/daemon/connection.h"
#include "lib/client.h"

namespace sigmad::cli {

// One daemon's own id and the replica (its canonical address) it is on.
struct ReplicaId {
  std::string replica;
  std::string id;
};

class Replicas {
 public:
  // Parses the list (client::ParseAddressList: empty entries and repeats
  // are errors). Connects to nothing yet.
  explicit Replicas(const ConnectionFlags& flags);

  // The canonical addresses, in the order given.
  const std::vector<std::string>& names() const { return names_; }
  bool several() const { return names_.size() > 1; }

  // A connection to the replica, opened and greeted (hello) on first use.
  client::Client& At(const std::string& replica);

  // The replica a placement key (a new session's first tag) goes to.
  const std::string& PlaceOf(const std::string& key) const;

  // "ID@REPLICA" with several replicas, "ID" with one.
  std::string Qualify(const std::string& id, const std::string& replica) const;

  // "ID@HOST:PORT" (the address must be one of the list) or a bare "ID",
  // which needs a single replica. `what` names it in errors ("session").
  ReplicaId Resolve(const std::string& text, const std::string& what) const;

 private:
  ConnectionFlags flags_;
  std::vector<std::string> names_;
  std::map<std::string, client::Client> clients_;
};

}  // namespace sigmad::cli
