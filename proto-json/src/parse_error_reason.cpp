#include "parse_error_reason.h"

#include <string_view>

namespace sigmad {

std::string ParseErrorReason(const std::string& what) {
  std::string_view reason = what;
  if (const auto end = reason.find("] "); end != std::string_view::npos) {
    reason.remove_prefix(end + 2);
  }
  if (reason.starts_with("parse error")) {
    if (const auto colon = reason.find(": "); colon != std::string_view::npos) {
      reason.remove_prefix(colon + 2);
    }
  }
  return std::string(reason);
}

}  // namespace sigmad
