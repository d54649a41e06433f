#include "cli/daemon/iteration_lines.h"

#include <ostream>
#include <utility>

namespace sigmad::cli {

using nlohmann::json;

IterationLines::IterationLines(std::string shown, std::ostream& out)
    : shown_(std::move(shown)), out_(out) {}

void IterationLines::Progress(const json& params) {
  if (!caught_up_) {
    early_.push_back(params);
    return;
  }
  Print(params);
}

void IterationLines::Catch(const json& job) {
  for (const json& entry : job.value("history", json::array())) {
    json params = entry;
    params.erase("elapsed_s");
    params["iterations"] = job.value("iterations", 0);
    Print(std::move(params));
  }
  caught_up_ = true;
  for (const json& params : early_) Print(params);
  early_.clear();
}

void IterationLines::Print(json params) {
  const int iteration = params.value("iteration", 0);
  if (iteration <= printed_) return;
  printed_ = iteration;
  params["job"] = shown_;
  // As PrintJson writes a document (invalid UTF-8 replaced).
  out_ << params.dump(-1, ' ', false, json::error_handler_t::replace) << "\n"
       << std::flush;
}

}  // namespace sigmad::cli
