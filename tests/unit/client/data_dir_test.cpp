// Where sigmactl finds data/: the checkout it runs in, the checkout it was
// built in, the installed copy beside it, in that order, or none.
#include "cli/files/data_dir.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace sigmad::cli {
namespace {

namespace fs = std::filesystem;

class DataDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("data_dir_test_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }

  static void Touch(const fs::path& file, const std::string& text = "x\n") {
    fs::create_directories(file.parent_path());
    std::ofstream(file) << text;
  }
  // A checkout: data/README.md beside a CMakeLists.txt.
  fs::path Checkout(const std::string& name) {
    const fs::path dir = root_ / name;
    Touch(dir / "CMakeLists.txt");
    Touch(dir / "data" / "README.md");
    return dir;
  }
  // BUILD/bin/sigmactl beside BUILD/CMakeCache.txt naming `source`.
  fs::path BuildTreeOf(const fs::path& source) {
    const fs::path build = root_ / "build";
    Touch(build / "CMakeCache.txt",
          "CMAKE_CACHEFILE_DIR:INTERNAL=" + build.string() +
              "\nCMAKE_HOME_DIRECTORY:INTERNAL=" + source.string() + "\n");
    Touch(build / "bin" / "sigmactl");
    return build / "bin" / "sigmactl";
  }
  // PREFIX/bin/sigmactl, with PREFIX/share/sigmad/data if `with_data`.
  fs::path Installed(bool with_data) {
    const fs::path prefix = root_ / "prefix";
    Touch(prefix / "bin" / "sigmactl");
    if (with_data) Touch(prefix / "share" / "sigmad" / "data" / "README.md");
    return prefix / "bin" / "sigmactl";
  }
  fs::path Elsewhere() {
    fs::create_directories(root_ / "elsewhere");
    return root_ / "elsewhere";
  }

  fs::path root_;
};

TEST_F(DataDirTest, ACheckoutInTheCurrentDirectoryComesFirst) {
  const fs::path checkout = Checkout("checkout");
  EXPECT_EQ(FindDataDir({checkout, Installed(true)}), fs::path("data"));
  EXPECT_EQ(FindDataDir({checkout, BuildTreeOf(Checkout("other"))}),
            fs::path("data"));
}

TEST_F(DataDirTest, ABuildTreesSigmactlFindsTheCheckoutItWasBuiltFrom) {
  const fs::path checkout = Checkout("checkout");
  EXPECT_EQ(FindDataDir({Elsewhere(), BuildTreeOf(checkout)}),
            checkout / "data");
}

TEST_F(DataDirTest, AnInstalledSigmactlFindsTheShareDirectory) {
  const fs::path exe = Installed(true);
  EXPECT_EQ(InstalledDataDir(exe),
            root_ / "prefix" / "share" / "sigmad" / "data");
  EXPECT_EQ(FindDataDir({Elsewhere(), exe}), InstalledDataDir(exe));
}

TEST_F(DataDirTest, NothingFoundIsNothing) {
  EXPECT_EQ(FindDataDir({Elsewhere(), Installed(false)}), std::nullopt);
  EXPECT_EQ(FindDataDir({fs::path(), fs::path()}), std::nullopt);
  // Half a checkout is none: data/ without the CMakeLists.txt beside it.
  Touch(root_ / "half" / "data" / "README.md");
  EXPECT_EQ(FindDataDir({root_ / "half", Installed(false)}), std::nullopt);
  // A build tree whose source is gone.
  EXPECT_EQ(FindDataDir({Elsewhere(), BuildTreeOf(root_ / "gone")}),
            std::nullopt);
}

TEST_F(DataDirTest, ThisProcessSearchesFromItsOwnDirectoryAndExecutable) {
  const DataDirSearch search = ThisProcessSearch();
  EXPECT_EQ(search.current, fs::current_path());
  EXPECT_EQ(search.executable.filename(), "client_test");
}

}  // namespace
}  // namespace sigmad::cli
