#include "sigmad/proto/json_text.h"

#include <array>
#include <cmath>
#include <nlohmann/json.hpp>

namespace sigmad {

void AppendJsonDouble(std::string& out, double value) {
  // What nlohmann's serializer::dump_float does, with the same function.
  if (!std::isfinite(value)) {
    out.append("null");
    return;
  }
  std::array<char, 64> buffer;
  const char* end = nlohmann::detail::to_chars(
      buffer.data(), buffer.data() + buffer.size(), value);
  out.append(buffer.data(), static_cast<std::size_t>(end - buffer.data()));
}

}  // namespace sigmad
