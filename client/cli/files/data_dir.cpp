#include "cli/files/data_dir.h"

#include <fstream>
#include <system_error>

#include "sigmad/error.h"

// The installed data relative to the installed sigmactl's folder; CMake
// passes it from GNUInstallDirs (client/CMakeLists.txt).
#ifndef SIGMAD_DATA_FROM_BINDIR
#define SIGMAD_DATA_FROM_BINDIR "../share/sigmad/data"
#endif

namespace sigmad::cli {
namespace {

namespace fs = std::filesystem;

bool IsFile(const fs::path& path) {
  std::error_code error;
  return fs::is_regular_file(path, error);
}

// A checkout: data/README.md beside a CMakeLists.txt.
bool IsCheckout(const fs::path& dir) {
  return !dir.empty() && IsFile(dir / "CMakeLists.txt") &&
         IsFile(dir / "data" / "README.md");
}

// The source tree of the build tree `executable` sits in (BUILD/bin/NAME
// beside BUILD/CMakeCache.txt), or empty.
fs::path SourceOfBuildTree(const fs::path& executable) {
  if (executable.empty()) return {};
  std::ifstream cache(executable.parent_path().parent_path() /
                      "CMakeCache.txt");
  const std::string key = "CMAKE_HOME_DIRECTORY:INTERNAL=";
  std::string line;
  while (std::getline(cache, line)) {
    if (line.rfind(key, 0) == 0) return fs::path(line.substr(key.size()));
  }
  return {};
}

}  // namespace

DataDirSearch ThisProcessSearch() {
  DataDirSearch search;
  std::error_code error;
  search.current = fs::current_path(error);
  if (error) search.current.clear();
  search.executable = fs::read_symlink("/proc/self/exe", error);
  if (error) search.executable.clear();
  return search;
}

fs::path InstalledDataDir(const fs::path& executable) {
  return (executable.parent_path() / SIGMAD_DATA_FROM_BINDIR)
      .lexically_normal();
}

std::optional<fs::path> FindDataDir(const DataDirSearch& search) {
  if (IsCheckout(search.current)) return fs::path("data");
  const fs::path source = SourceOfBuildTree(search.executable);
  if (IsCheckout(source)) return source / "data";
  if (!search.executable.empty()) {
    const fs::path installed = InstalledDataDir(search.executable);
    if (IsFile(installed / "README.md")) return installed;
  }
  return std::nullopt;
}

fs::path DataDir(const std::string& sub, const std::string& flag) {
  const DataDirSearch search = ThisProcessSearch();
  if (const std::optional<fs::path> dir = FindDataDir(search)) {
    return *dir / sub;
  }
  const std::string exe =
      search.executable.empty() ? "sigmactl" : search.executable.string();
  throw InvalidArgumentError(
      "no data directory to read " + sub + "/ from: the current directory (" +
      search.current.string() +
      ") is not a checkout (data/README.md beside a CMakeLists.txt), " + exe +
      " is not in a checkout's build tree, and there is no installed copy "
      "at " +
      InstalledDataDir(search.executable).string() + "; give " + flag +
      " FOLDER");
}

std::string DataDirRule(const std::string& sub) {
  return "Default: data/" + sub +
         " of the checkout run in (the current directory) or built in (this "
         "sigmactl's build tree), else of the installed copy, "
         "PREFIX/share/sigmad/data/" +
         sub + " beside PREFIX/bin/sigmactl";
}

std::string DataDirDefault(const std::string& sub) {
  const std::optional<fs::path> dir = FindDataDir(ThisProcessSearch());
  if (!dir) return "none found: give it";
  return (*dir / sub).string();
}

}  // namespace sigmad::cli
