#include "stored_record.h"

#include <string>

#include "sigmad/error.h"

namespace sigmad::server {

nlohmann::json DecodeStoredRecord(std::string_view bytes) {
  try {
    return nlohmann::json::parse(bytes);
  } catch (const nlohmann::json::exception& e) {
    throw ParseError("a stored record", 0,
                     std::string("not JSON: ") + e.what());
  }
}

}  // namespace sigmad::server
