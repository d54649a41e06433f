#include "cli/daemon/replicas.h"

#include <algorithm>

#include "lib/address_list.h"
#include "lib/placement.h"
#include "sigmad/error.h"

namespace sigmad::cli {

Replicas::Replicas(const ConnectionFlags& flags)
    : flags_(flags),
      names_(client::AddressNames(
          client::ParseAddressList(ResolveAddress(flags.addr)))) {}

client::Client& Replicas::At(const std::string& replica) {
  auto it = clients_.find(replica);
  if (it == clients_.end()) {
    ConnectionFlags one = flags_;
    one.addr = replica;
    it = clients_.emplace(replica, OpenClient(one)).first;
  }
  return it->second;
}

const std::string& Replicas::PlaceOf(const std::string& key) const {
  return names_[client::PlaceKey(names_, key)];
}

std::string Replicas::Qualify(const std::string& id,
                              const std::string& replica) const {
  return several() ? id + "@" + replica : id;
}

ReplicaId Replicas::Resolve(const std::string& text,
                            const std::string& what) const {
  const std::size_t at = text.find('@');
  if (at == std::string::npos) {
    if (several()) {
      throw InvalidArgumentError(
          what + " '" + text + "': ids are per daemon and " +
          std::to_string(names_.size()) +
          " addresses were given; write it as " + text +
          "@HOST:PORT, one of them (sigmactl sessions and sigmactl jobs "
          "list ids that way)");
    }
    return {names_.front(), text};
  }
  const std::string id = text.substr(0, at);
  if (id.empty()) {
    throw InvalidArgumentError(what + " '" + text + "': no id before '@'");
  }
  const std::string replica =
      client::ParseAddress(text.substr(at + 1)).ToString();
  if (std::find(names_.begin(), names_.end(), replica) == names_.end()) {
    throw InvalidArgumentError(what + " '" + text + "': " + replica +
                               " is not one of the addresses given (--addr "
                               "or SIGMAD_ADDR)");
  }
  return {replica, id};
}

}  // namespace sigmad::cli
