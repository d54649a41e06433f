#include "numbered_id.h"

namespace sigmad::server {

std::optional<std::uint64_t> ParseNumberedId(std::string_view id, char prefix) {
  constexpr std::size_t kMaxDigits = 19;  // 10^19 - 1 < 2^64
  if (id.size() < 3 || id.size() > 2 + kMaxDigits || id[0] != prefix ||
      id[1] != '-') {
    return std::nullopt;
  }
  std::uint64_t number = 0;
  for (const char c : id.substr(2)) {
    if (c < '0' || c > '9') return std::nullopt;
    number = number * 10 + static_cast<std::uint64_t>(c - '0');
  }
  return number;
}

}  // namespace sigmad::server
