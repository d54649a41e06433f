// Ids of the form "<prefix>-<number>" ("s-12" for sessions, "j-3" for jobs)
// and the logs named after them ("s-12.log").
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace sigmad::server {

// "s-12" with prefix 's' → 12. nullopt unless the id is the prefix, a dash
// and 1 to 19 decimal digits (so the number always fits in 64 bits).
std::optional<std::uint64_t> ParseNumberedId(std::string_view id, char prefix);

}  // namespace sigmad::server
