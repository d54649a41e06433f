// A session's record as the store keeps it: {"op": ..., ...} as JSON text.
// Decoded one record at a time where it is replayed.
#pragma once

#include <nlohmann/json.hpp>
#include <string_view>

namespace sigmad::server {

// The record's document. Throws ParseError when the bytes are not one.
nlohmann::json DecodeStoredRecord(std::string_view bytes);

}  // namespace sigmad::server
