// sigmactl learn under mpirun: 1, 2 and 3 ranks (oversubscribed on this
// machine) must learn the same model, history and test accuracy as one
// process, bit for bit, for every method; a failure on one rank ends the
// whole job with that rank's message.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "run_command.h"

namespace {

using sigmad::testing::CommandResult;

// Oversubscribed (3 ranks on 2 cores), as root where CI runs, and without
// the shared-memory transport's single-copy mode, which containers without
// ptrace rights refuse.
std::string Mpirun(int ranks) {
#ifdef SIGMAD_MPIEXEC
  return std::string(SIGMAD_MPIEXEC) +
         " --oversubscribe --mca btl_vader_single_copy_mechanism none" +
         (::geteuid() == 0 ? " --allow-run-as-root" : "") + " -np " +
         std::to_string(ranks) + " ";
#else
  (void)ranks;
  return {};
#endif
}

// Bounded in time whatever happens: a hung job fails the test, not ctest.
CommandResult RunSigmactl(const std::string& prefix, const std::string& args) {
  return sigmad::testing::RunCommand("timeout 120 " + prefix + SIGMACTL_PATH +
                                     " " + args);
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

// The JSON lines of a learn --json run without what timing or the number
// of ranks may change.
std::vector<std::string> Deterministic(const std::string& out) {
  std::vector<std::string> lines;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] != '{') continue;
    nlohmann::json j = nlohmann::json::parse(line);
    for (const char* key : {"elapsed_s", "iteration_s", "time_per_iteration_s",
                            "total_s", "mpi"}) {
      j.erase(key);
    }
    lines.push_back(j.dump());
  }
  return lines;
}

class SigmactlMpi : public ::testing::Test {
 protected:
  void SetUp() override {
#ifndef SIGMAD_MPIEXEC
    GTEST_SKIP() << "built without MPI (SIGMAD_WITH_MPI=OFF)";
#endif
    dir_ = std::filesystem::temp_directory_path() /
           ("sigmactl_mpi_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const {
    return (dir_ / name).string();
  }

  void Generate(const std::string& args, const std::string& name) {
    const CommandResult gen =
        RunSigmactl("", "generate " + args + " --out " + Path(name));
    ASSERT_EQ(gen.status, 0) << gen.out;
  }

  // learn with `args` alone and on each of `ranks`: the same bits.
  void ExpectSameOnRanks(const std::string& args,
                         const std::vector<int>& ranks) {
    const CommandResult plain = RunSigmactl(
        "", "learn " + args + " --json --out " + Path("plain.json"));
    ASSERT_EQ(plain.status, 0) << plain.out;
    const std::vector<std::string> expected = Deterministic(plain.out);
    ASSERT_GE(expected.size(), 1u) << plain.out;
    const std::string model = ReadFile(Path("plain.json"));
    ASSERT_FALSE(model.empty());
    for (int n : ranks) {
      SCOPED_TRACE("ranks " + std::to_string(n));
      const std::string out = Path("mpi" + std::to_string(n) + ".json");
      const CommandResult mpi =
          RunSigmactl(Mpirun(n), "learn " + args + " --json --out " + out);
      ASSERT_EQ(mpi.status, 0) << mpi.out;
      // Rank 0 alone prints: one copy of every line.
      EXPECT_EQ(Deterministic(mpi.out), expected) << mpi.out;
      EXPECT_EQ(ReadFile(out), model);
    }
  }

  std::filesystem::path dir_;
};

TEST_F(SigmactlMpi, FdLevenbergMarquardtOnD1MatchesOneProcess) {
  Generate("--preset d1 -n 5 -t 60 --seed 11", "d1.json");
  Generate("--preset d1 -n 2 -t 60 --seed 12", "test.json");
  ExpectSameOnRanks("--train " + Path("d1.json") + " --test " +
                        Path("test.json") +
                        " --method fd --iterations 3 --threads 1",
                    {1, 2, 3});
}

TEST_F(SigmactlMpi, FdCentralAdamOnD1MatchesOneProcess) {
  Generate("--preset d1 -n 4 -t 50 --seed 13", "d1.json");
  ExpectSameOnRanks("--train " + Path("d1.json") +
                        " --method fd-central --optimizer adam "
                        "--iterations 3 --threads 2",
                    {2, 3});
}

TEST_F(SigmactlMpi, IftOnD1AndD2MatchesOneProcess) {
  Generate("--preset d1 -n 5 -t 60 --seed 14", "d1.json");
  Generate("--preset d2 -n 4 -t 50 --seed 15", "d2.json");
  Generate("--preset d2 -n 2 -t 50 --seed 16", "test.json");
  ExpectSameOnRanks(
      "--train " + Path("d1.json") + " --method ift --iterations 4 --threads 1",
      {1, 2, 3});
  ExpectSameOnRanks("--train " + Path("d2.json") + " --test " +
                        Path("test.json") +
                        " --method ift --optimizer gd --iterations 3",
                    {3});
}

TEST_F(SigmactlMpi, LeoAndMleOnD2MatchOneProcess) {
  Generate("--preset d2 -n 5 -t 50 --seed 17", "d2.json");
  ExpectSameOnRanks(
      "--train " + Path("d2.json") + " --method leo --iterations 3", {1, 2, 3});
  ExpectSameOnRanks("--train " + Path("d2.json") + " --method mle", {3});
}

// A rank with no trajectory still takes part in every gather.
TEST_F(SigmactlMpi, MoreRanksThanTrajectoriesMatchesOneProcess) {
  Generate("--preset d2 -n 2 -t 50 --seed 5", "d2.json");
  ExpectSameOnRanks(
      "--train " + Path("d2.json") + " --method ift --iterations 3", {3});
}

TEST_F(SigmactlMpi, FdOnPlazaMatchesOneProcess) {
  const std::string data = std::getenv("SIGMAD_DATA_DIR")
                               ? std::getenv("SIGMAD_DATA_DIR")
                               : SIGMAD_SOURCE_DATA_DIR;
  const CommandResult import =
      RunSigmactl("", "import plaza --dir " + data +
                          "/plaza --name plaza1 --out " + Path("plaza.json"));
  ASSERT_EQ(import.status, 0) << import.out;
  ExpectSameOnRanks("--train " + Path("plaza.json") +
                        " --method fd --iterations 2 --threads 1",
                    {3});
}

// A trajectory whose replay fails (a pose no factor reaches) that only the
// last rank replays: every rank stops with its message, as one process does.
TEST_F(SigmactlMpi, FailureOnOneRankEndsEveryRankWithItsMessage) {
  Generate("--preset d1 -n 3 -t 40 --seed 18", "d1.json");
  nlohmann::json d = nlohmann::json::parse(ReadFile(Path("d1.json")));
  auto& steps = d["trajectories"][2]["steps"];
  steps[20]["factors"] = nlohmann::json::array();
  steps[21]["factors"] = nlohmann::json::array();
  std::ofstream(Path("bad.json")) << d.dump();
  const std::string args = "learn --train " + Path("bad.json") +
                           " --method fd --optimizer gd --iterations 3";
  const CommandResult plain = RunSigmactl("", args);
  ASSERT_NE(plain.status, 0) << plain.out;
  const std::size_t at = plain.out.find("error:");
  ASSERT_NE(at, std::string::npos) << plain.out;
  const std::string message =
      plain.out.substr(at, plain.out.find('\n', at) - at);
  const CommandResult mpi = RunSigmactl(Mpirun(3), args);
  EXPECT_NE(mpi.status, 0) << mpi.out;
  EXPECT_NE(mpi.out.find(message), std::string::npos) << mpi.out;
  EXPECT_EQ(mpi.out.find("\n" + message, mpi.out.find(message) + 1),
            std::string::npos)
      << "printed by more than one rank: " << mpi.out;
}

// A failure rank 0 alone has (the model file cannot be written) aborts the
// job instead of leaving the other ranks waiting.
TEST_F(SigmactlMpi, FailureOfRankZeroAloneAbortsTheJob) {
  Generate("--preset d1 -n 3 -t 40 --seed 19", "d1.json");
  const CommandResult mpi = RunSigmactl(
      Mpirun(2), "learn --train " + Path("d1.json") + " --method mle --out " +
                     Path("no/such/dir/model.json"));
  EXPECT_NE(mpi.status, 0) << mpi.out;
  EXPECT_NE(mpi.status, 124) << "timed out: " << mpi.out;
  EXPECT_NE(mpi.out.find("rank 0:"), std::string::npos) << mpi.out;
}

}  // namespace
