// The one daemon a learning request runs on. learn.gradient and learn.start
// take selections ({"sessions": [id, ...]} or {"tag": t}) of one daemon's
// sessions, so with several replicas the sessions must all be on one:
// qualified ids name theirs, and a tag is looked up on every replica
// (session.list). Sessions streamed with the same first tag are on one
// replica by placement (lib/placement.h), which is how a learning job's
// train and test sessions stay together.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/daemon/replicas.h"

namespace sigmad::cli {

// The replica holding every session the selections name; the selections'
// ids are rewritten to that daemon's own. A tag no replica has goes to the
// replica it places on (whose daemon then reports it). Throws
// InvalidArgumentError, saying where each selection's sessions are, when
// they span replicas.
std::string ReplicaOfSelections(Replicas& replicas,
                                const std::vector<nlohmann::json*>& selections);

}  // namespace sigmad::cli
