// JSON numbers written straight into a string, byte for byte as nlohmann's
// dump() (DumpLine) writes them, for replies built without a DOM: doubles
// in nlohmann's shortest round-trip form ("0.0", "41.5", "1e-06",
// "1.2345678901234568e+29"; null when not finite), integers in decimal.
#pragma once

#include <charconv>
#include <concepts>
#include <string>

namespace sigmad {

void AppendJsonDouble(std::string& out, double value);

template <std::integral T>
void AppendJsonInteger(std::string& out, T value) {
  char buffer[24];
  const auto end = std::to_chars(buffer, buffer + sizeof(buffer), value).ptr;
  out.append(buffer, end);
}

}  // namespace sigmad
