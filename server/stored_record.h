// A session's record as the store keeps it: {"op": ..., ...} as JSON text,
// or an accepted session.update in the compact form of compact_update.h
// (format versions 4 and 5 of record_log.h; older files hold JSON text
// only). Decoded one record at a time where it is replayed.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "sigmad/proto/messages.h"

namespace sigmad::server {

// The record of an accepted session.update: compact when its parsed params
// come back from it bit for bit, else {"op":"update","params":...} as text.
std::string UpdateRecord(const SessionUpdateParams& input,
                         const nlohmann::json& params);
// {"op": op, "params": params} as JSON text, without copying params.
std::string JsonRecord(const char* op, const nlohmann::json& params);

// The record's document (a compact update is {"op": "update"} alone: its
// params are DecodeCompactUpdate's). Throws ParseError when the bytes are
// not a record.
nlohmann::json DecodeStoredRecord(std::string_view bytes);

}  // namespace sigmad::server
