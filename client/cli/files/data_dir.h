// Where sigmactl finds the data it ships with (data/: the Plaza runs and
// the public pose graphs, with their READMEs naming sources and licences),
// for every flag that defaults to it (import plaza's --dir, reproduce
// --plaza-data). The first of:
//   1. a checkout in the current directory: data/README.md beside a
//      CMakeLists.txt; then "data", relative, as the README's commands
//      write it;
//   2. the checkout a build tree's sigmactl was built from: the executable
//      in BUILD/bin beside BUILD/CMakeCache.txt, whose
//      CMAKE_HOME_DIRECTORY is a checkout as in 1;
//   3. the installed copy: PREFIX/bin/sigmactl finds
//      PREFIX/share/sigmad/data (holding README.md), as `cmake --install`
//      lays it out (GNUInstallDirs' DATADIR);
// else none, and the command's flag must name the folder.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace sigmad::cli {

// What the search starts from.
struct DataDirSearch {
  std::filesystem::path current;     // the current directory
  std::filesystem::path executable;  // this program, symlinks resolved
};

// This process's: std::filesystem::current_path() and /proc/self/exe.
DataDirSearch ThisProcessSearch();

// The data directory of the rules above, or nullopt.
std::optional<std::filesystem::path> FindDataDir(const DataDirSearch& search);

// The installed copy an executable at `executable` would use (rule 3).
std::filesystem::path InstalledDataDir(const std::filesystem::path& executable);

// FindDataDir(ThisProcessSearch()) / sub. Throws InvalidArgumentError when
// there is none, naming the places looked in and `flag`, which names the
// folder instead.
std::filesystem::path DataDir(const std::string& sub, const std::string& flag);

// For --help: what DataDir(sub, ...) gives here, or that there is none.
std::string DataDirDefault(const std::string& sub);

// For --help: the rule above in a sentence, for data/`sub`.
std::string DataDirRule(const std::string& sub);

}  // namespace sigmad::cli
