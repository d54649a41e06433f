#include "sigmad/proto/json_limits.h"

#include <cstdint>

#include "parse_error_reason.h"
#include "sigmad/proto/rpc_error.h"

namespace sigmad {
namespace {

using nlohmann::json;

[[noreturn]] void Reject(const std::string& what, std::size_t byte) {
  throw RpcError(RpcErrorCode::kParseError,
                 "invalid JSON at byte " + std::to_string(byte) + ": " + what);
}

// The length of the UTF-8 sequence at text[i], or 0 if it is not valid.
std::size_t Utf8SequenceLength(std::string_view text, std::size_t i) {
  const auto byte = [&](std::size_t k) {
    return static_cast<unsigned char>(text[k]);
  };
  const unsigned char b0 = byte(i);
  if (b0 < 0x80) return 1;
  std::size_t length = 0;
  unsigned char lo = 0x80;
  unsigned char hi = 0xBF;
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    length = 2;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    length = 3;
    if (b0 == 0xE0) lo = 0xA0;  // overlong
    if (b0 == 0xED) hi = 0x9F;  // surrogates
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    length = 4;
    if (b0 == 0xF0) lo = 0x90;  // overlong
    if (b0 == 0xF4) hi = 0x8F;  // above U+10FFFF
  } else {
    return 0;
  }
  if (i + length > text.size()) return 0;
  const unsigned char b1 = byte(i + 1);
  if (b1 < lo || b1 > hi) return 0;
  for (std::size_t k = 2; k < length; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
  }
  return length;
}

// Calls visit(i) for each byte i of `text` outside JSON strings (their
// quotes are not visited either) until visit returns true; returns that i,
// or npos.
template <typename Visit>
std::size_t FindOutsideStrings(std::string_view text, Visit visit) {
  bool in_string = false;
  bool escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (visit(i)) {
      return i;
    }
  }
  return std::string_view::npos;
}

// Where the number nlohmann names in "number overflow parsing '1e999'"
// stands in the frame: the first occurrence outside a string that no other
// number character touches (0 if it cannot be found).
std::size_t OverflowOffset(std::string_view frame, const std::string& what) {
  const std::size_t open = what.find('\'');
  const std::size_t close = what.rfind('\'');
  if (open == std::string::npos || close <= open) return 0;
  const std::string literal = what.substr(open + 1, close - open - 1);
  const auto number_char = [](char c) {
    return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' ||
           c == 'e' || c == 'E';
  };
  const std::size_t at = FindOutsideStrings(frame, [&](std::size_t i) {
    return frame.substr(i, literal.size()) == literal &&
           (i == 0 || !number_char(frame[i - 1])) &&
           (i + literal.size() == frame.size() ||
            !number_char(frame[i + literal.size()]));
  });
  return at == std::string_view::npos ? 0 : at;
}

}  // namespace

std::string ValidateUtf8(std::string_view text) {
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t length = Utf8SequenceLength(text, i);
    if (length == 0) return "invalid UTF-8 at byte " + std::to_string(i);
    i += length;
  }
  return "";
}

std::size_t FindExcessNesting(std::string_view text, int max_depth) {
  int depth = 0;
  return FindOutsideStrings(text, [&](std::size_t i) {
    const char c = text[i];
    if (c == '[' || c == '{') return ++depth > max_depth;
    if (c == ']' || c == '}') --depth;
    return false;
  });
}

json ParseFrame(std::string_view frame, int max_depth) {
  if (const std::size_t nul = frame.find('\0'); nul != frame.npos) {
    Reject("NUL byte", nul);
  }
  for (std::size_t i = 0; i < frame.size();) {
    const std::size_t length = Utf8SequenceLength(frame, i);
    if (length == 0) Reject("invalid UTF-8", i);
    i += length;
  }
  if (const std::size_t deep = FindExcessNesting(frame, max_depth);
      deep != frame.npos) {
    Reject("nested deeper than " + std::to_string(max_depth) + " levels", deep);
  }
  try {
    return json::parse(frame.begin(), frame.end());
  } catch (const json::parse_error& e) {
    Reject(ParseErrorReason(e.what()), e.byte == 0 ? 0 : e.byte - 1);
  } catch (const json::out_of_range& e) {
    // A number too large for a double (1e999): JSON has no other way to
    // write a non-finite number.
    Reject(std::string("a number out of range: ") + ParseErrorReason(e.what()),
           OverflowOffset(frame, e.what()));
  }
}

}  // namespace sigmad
