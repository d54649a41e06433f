// A comma-separated list of daemon addresses ("a:7474,b:7474"): the replicas
// of a daemon tier (lib/placement.h places sessions on them).
#pragma once

#include <string>
#include <vector>

#include "lib/address.h"

namespace sigmad::client {

// Parses each entry with ParseAddress; spaces around an entry are dropped.
// Throws InvalidArgumentError on an empty list, an empty entry ("a,,b", a
// trailing comma) or one address given twice (compared in canonical form:
// ":7474" and "127.0.0.1:7474" are the same), naming the entry.
std::vector<Address> ParseAddressList(const std::string& text);

// The canonical "host:port" of each address: the replica names.
std::vector<std::string> AddressNames(const std::vector<Address>& addresses);

}  // namespace sigmad::client
