// The directory of the data files tests read (the repo's data/), passed to
// tests by CTest as SIGMAD_DATA_DIR.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

namespace sigmad::testing {

// The path of `name` under SIGMAD_DATA_DIR, else under the source tree's
// data/ (a test binary run by hand). The repo carries every file, so a
// missing one is a failure of the test that reads it, never a skip.
inline std::string DataFile(const std::string& name) {
  const char* dir = std::getenv("SIGMAD_DATA_DIR");
  const std::filesystem::path root =
      dir != nullptr && *dir != '\0'
          ? std::filesystem::path(dir)
          : std::filesystem::path(SIGMAD_SOURCE_DATA_DIR);
  return (root / name).string();
}

}  // namespace sigmad::testing
