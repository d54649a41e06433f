// What a response line holds at its top level, found without building a
// JSON DOM: which request it answers and whether with a result or an error.
// For a client that does not read the results (a load generator), where
// parsing every estimate would cost more than the request itself.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace sigmad::client {

struct ReplyShape {
  std::optional<std::uint64_t> id;  // when "id" is an unsigned integer
  bool has_result = false;
  bool has_error = false;
  bool has_method = false;  // a notification (or a request) from the server
};

// Scans one line that should hold one JSON object. The members' values are
// skipped, not parsed: strings to their closing quote, arrays and objects
// to their matching bracket, other values to the next delimiter; only the
// id's digits are read. Nothing when the line is not such an object as far
// as this can tell (a batch, unbalanced brackets, trailing text, an escaped
// or repeated member name, nesting past 64): the caller parses it in full.
std::optional<ReplyShape> ScanReply(std::string_view line);

}  // namespace sigmad::client
