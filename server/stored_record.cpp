#include "stored_record.h"

#include <string>

#include "compact_update.h"
#include "sigmad/error.h"

namespace sigmad::server {

std::string UpdateRecord(const SessionUpdateParams& input,
                         const nlohmann::json& params) {
  if (std::optional<std::string> compact = EncodeCompactUpdate(input)) {
    return std::move(*compact);
  }
  return JsonRecord("update", params);
}

std::string JsonRecord(const char* op, const nlohmann::json& params) {
  return std::string(R"({"op":")") + op + R"(","params":)" + params.dump() +
         "}";
}

nlohmann::json DecodeStoredRecord(std::string_view bytes) {
  if (IsCompactUpdate(bytes)) return {{"op", "update"}};
  try {
    return nlohmann::json::parse(bytes);
  } catch (const nlohmann::json::exception& e) {
    throw ParseError("a stored record", 0,
                     std::string("not JSON: ") + e.what());
  }
}

}  // namespace sigmad::server
