// A one-line progress bar on a terminal (stderr); silent when stderr is not
// a terminal, so scripts and logs stay clean.
#pragma once

#include <string>

namespace sigmad::cli {

class ProgressBar {
 public:
  // `enabled` is further limited to stderr being a terminal.
  ProgressBar(int total, bool enabled);
  ~ProgressBar();
  void Update(int done, const std::string& status);
  void Finish();

 private:
  int total_;
  bool enabled_;
  bool finished_ = false;
};

}  // namespace sigmad::cli
