// `learn --follow --json`'s iteration lines, one per iteration in order,
// whether an iteration reached this client as a job.progress notification or
// only in the job's history: a job can run iterations before job.subscribe
// takes effect (or end before it), and those have no notification here.
// Notifications that arrive before Catch has read the history wait for it.
#pragma once

#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace sigmad::cli {

class IterationLines {
 public:
  // Lines name the job `shown` and go to `out`, one JSON object a line.
  IterationLines(std::string shown, std::ostream& out);

  // A job.progress notification's params.
  void Progress(const nlohmann::json& params);

  // job.get's answer: its history entries are the progress of their
  // iterations without "job" and "iterations", with "elapsed_s".
  void Catch(const nlohmann::json& job);

 private:
  void Print(nlohmann::json params);

  std::string shown_;
  std::ostream& out_;
  bool caught_up_ = false;
  std::vector<nlohmann::json> early_;
  int printed_ = 0;
};

}  // namespace sigmad::cli
