#include "cli/daemon/iteration_lines.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

namespace sigmad::cli {
namespace {

using nlohmann::json;

json Progress(int iteration) {
  return {{"job", "j-1"},
          {"iteration", iteration},
          {"iterations", 3},
          {"loss", 1.0 / iteration}};
}

// The job.get answer of a job whose first `done` iterations ran.
json JobWithHistory(int done) {
  json history = json::array();
  for (int i = 1; i <= done; ++i) {
    json entry = Progress(i);
    entry.erase("job");
    entry.erase("iterations");
    entry["elapsed_s"] = 0.1 * i;
    history.push_back(entry);
  }
  return {{"job", "j-1"}, {"iterations", 3}, {"history", history}};
}

std::vector<json> Lines(const std::string& text) {
  std::vector<json> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    out.push_back(json::parse(line));
  }
  return out;
}

TEST(IterationLines, IterationsBeforeTheSubscriptionComeFromTheHistory) {
  std::ostringstream out;
  IterationLines lines("j-1@b", out);
  // Iteration 2 is notified while job.get is on its way; 1 ran before.
  lines.Progress(Progress(2));
  lines.Catch(JobWithHistory(2));
  lines.Progress(Progress(3));
  const std::vector<json> printed = Lines(out.str());
  ASSERT_EQ(printed.size(), 3u) << out.str();
  for (int i = 0; i < 3; ++i) {
    json expected = Progress(i + 1);
    expected["job"] = "j-1@b";
    EXPECT_EQ(printed[i], expected) << out.str();
  }
}

TEST(IterationLines, AJobThatEndedBeforeTheSubscriptionPrintsEveryIteration) {
  std::ostringstream out;
  IterationLines lines("j-1", out);
  lines.Catch(JobWithHistory(3));
  const std::vector<json> printed = Lines(out.str());
  ASSERT_EQ(printed.size(), 3u) << out.str();
  EXPECT_EQ(printed[0], Progress(1));
  EXPECT_EQ(printed[2], Progress(3));
}

TEST(IterationLines, NothingIsPrintedTwiceOrBeforeTheHistory) {
  std::ostringstream out;
  IterationLines lines("j-1", out);
  lines.Progress(Progress(1));
  EXPECT_EQ(out.str(), "");  // held until the history is read
  lines.Catch(JobWithHistory(1));
  lines.Progress(Progress(1));
  lines.Progress(Progress(2));
  const std::vector<json> printed = Lines(out.str());
  ASSERT_EQ(printed.size(), 2u) << out.str();
  EXPECT_EQ(printed[1], Progress(2));
}

}  // namespace
}  // namespace sigmad::cli
