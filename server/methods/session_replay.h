// A stored session's records fed back through the update path: at a
// restart (recovery.h), and to rebuild a fixed-lag session's whole stream
// for learning, which its window no longer holds.
#pragma once

#include <string_view>
#include <vector>

#include "session_registry.h"
#include "sigmad/data/trajectory.h"
#include "store.h"

namespace sigmad::server {

// Applies the records (a create or a snapshot first, then updates) to `s`,
// decoding each as it comes. On the session's queue. Throws IoError for a
// record out of place, ParseError for one that does not decode.
void Replay(Session& s, const std::vector<std::string_view>& records);

// A fixed-lag session's whole stream, from its log: the records replayed
// into a full-history session made with the same params but no lag.
Trajectory StoredStream(const Store& store, const Session& s);

}  // namespace sigmad::server
