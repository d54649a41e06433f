#include "cli/files/parse_vector.h"

#include <charconv>
#include <cmath>
#include <vector>

#include "sigmad/error.h"

namespace sigmad::cli {

Eigen::VectorXd ParseVector(const std::string& text, int size,
                            const std::string& what) {
  std::vector<double> numbers;
  const char* p = text.data();
  const char* end = text.data() + text.size();
  while (p <= end) {
    const char* comma = std::find(p, end, ',');
    double value = 0.0;
    const auto [stop, ec] = std::from_chars(p, comma, value);
    if (ec != std::errc() || stop != comma || !std::isfinite(value)) {
      throw InvalidArgumentError(what + ": '" + std::string(p, comma) +
                                 "' is not a finite number (expected " +
                                 std::to_string(size) +
                                 " numbers separated by commas)");
    }
    numbers.push_back(value);
    p = comma + 1;
  }
  if (static_cast<int>(numbers.size()) != size) {
    throw InvalidArgumentError(what + ": expected " + std::to_string(size) +
                               " numbers separated by commas, got " +
                               std::to_string(numbers.size()));
  }
  return Eigen::Map<const Eigen::VectorXd>(numbers.data(), size);
}

}  // namespace sigmad::cli
