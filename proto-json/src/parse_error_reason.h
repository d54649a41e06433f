// nlohmann's parse-error text without its prefixes, for messages of our own:
// "[json.exception.parse_error.101] parse error at line 3, column 4: what"
// → "what" (the position is reported by the caller, as a byte or a line).
#pragma once

#include <string>

namespace sigmad {

std::string ParseErrorReason(const std::string& what);

}  // namespace sigmad
