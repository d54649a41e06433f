// Parsing one protocol frame with the limits of PROTOCOL.md enforced.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace sigmad {

inline constexpr int kDefaultMaxDepth = 64;

// Empty when `text` is valid UTF-8 (no overlong forms, no surrogates, at most
// U+10FFFF), else what is wrong and at which byte.
std::string ValidateUtf8(std::string_view text);

// The byte offset of the first '[' or '{' outside strings that opens more
// than `max_depth` levels of nesting, or npos when there is none. A scan of
// the bytes only: the value is never built.
std::size_t FindExcessNesting(std::string_view text, int max_depth);

// Parses one JSON value. Throws RpcError(kParseError) naming the byte on
// invalid JSON, a NUL byte, invalid UTF-8, or arrays/objects nested deeper
// than `max_depth` (`[1]` has depth 1). Depth, NUL and UTF-8 are checked by
// a scan of the bytes before the parser runs, so a too-deep value is never
// built (nlohmann 3.11 recurses when copying, dumping and destroying).
nlohmann::json ParseFrame(std::string_view frame,
                          int max_depth = kDefaultMaxDepth);

}  // namespace sigmad
