// The directory of the public pose graphs (../shared/data beside the
// checkout), passed to tests by CTest as SIGMAD_DATA_DIR.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

namespace sigmad::testing {

// Empty when the data is not available.
inline std::string DataFile(const std::string& name) {
  const char* dir = std::getenv("SIGMAD_DATA_DIR");
  if (!dir) return {};
  const std::filesystem::path path = std::filesystem::path(dir) / name;
  return std::filesystem::exists(path) ? path.string() : std::string();
}

}  // namespace sigmad::testing
