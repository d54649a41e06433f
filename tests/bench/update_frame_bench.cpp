// The serving path's own work per session.update, without the smoother, the
// kernel or the load generator sharing the cores: reading a request frame
// (the strict path's DOM and ParseSessionUpdateParams against the fast
// reader, update_frame.h) and writing its reply line (the result and the
// envelope as DOMs dumped, against the text writers). The frames are what
// sigmactl load sends: one d1 pose with its ground truth and its factors,
// members sorted. Prints figures; asserts nothing.
//   build/bin/update_frame_bench --benchmark_repetitions=5
//                                --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "session_registry.h"
#include "sigmad/data/nav2d.h"
#include "sigmad/proto/dispatcher.h"
#include "sigmad/proto/factor_json.h"
#include "sigmad/proto/json_limits.h"
#include "sigmad/proto/messages.h"
#include "sigmad/proto/update_frame.h"
#include "update_result.h"
#include "update_result_dom.h"

namespace sigmad::server {
namespace {

using nlohmann::json;

const std::vector<std::string>& Frames() {
  static const std::vector<std::string> frames = [] {
    Nav2dOptions options = Nav2dOptions::Preset("d1");
    options.steps = 300;
    options.seed = 1;
    const Dataset data = GenerateNav2d(options);
    const Trajectory& traj = data.trajectories[0];
    std::vector<std::string> out;
    for (std::size_t t = 0; t < traj.num_steps(); ++t) {
      json factors = json::array();
      for (const Factor& f : traj.StepFactors(t)) {
        factors.push_back(FactorToJson(f, data.generating_model));
      }
      const json params = {
          {"session", "s-17"},
          {"poses", {{{"key", t}, {"gt", PoseToJson(traj.ground_truth[t])}}}},
          {"factors", factors}};
      out.push_back(json({{"jsonrpc", "2.0"},
                          {"id", 1000 + t},
                          {"method", "session.update"},
                          {"params", params}})
                        .dump());
    }
    return out;
  }();
  return frames;
}

// What the dispatcher and ParseSessionUpdateParams do with a frame.
void BM_ReadStrict(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state) {
    const std::string& frame = Frames()[i++ % Frames().size()];
    const json request = ParseFrame(frame);
    SessionUpdateParams params = ParseSessionUpdateParams(request.at("params"));
    benchmark::DoNotOptimize(params);
  }
}
BENCHMARK(BM_ReadStrict);

void BM_ReadFast(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state) {
    const std::string& frame = Frames()[i++ % Frames().size()];
    std::optional<UpdateFrame> parsed =
        ReadUpdateFrame(frame, kDefaultMaxDepth);
    benchmark::DoNotOptimize(parsed);
  }
}
BENCHMARK(BM_ReadFast);

UpdateOutcome Outcome() {
  UpdateOutcome outcome;
  outcome.estimate.push_back(
      {211, PoseFromXyTheta(12.504871396474015, -3.2140070651423,
                            1.0471975511965976)});
  outcome.poses = 212;
  outcome.factors = 423;
  outcome.updates = 1;
  outcome.variables_reeliminated = 3;
  outcome.cliques_recomputed = 2;
  return outcome;
}

// The reply as the service built it before: the result and its envelope
// as DOMs, dumped (without the Responder, which BM_ReplyText includes).
void BM_ReplyDom(benchmark::State& state) {
  const UpdateOutcome outcome = Outcome();
  for (auto _ : state) {
    json result = test_util::UpdateResultDom(outcome, 41.25);
    std::string line = DumpLine(
        {{"jsonrpc", "2.0"}, {"id", 1211}, {"result", std::move(result)}});
    benchmark::DoNotOptimize(line);
  }
}
BENCHMARK(BM_ReplyDom);

// The reply as it is built now, through the Responder.
void BM_ReplyText(benchmark::State& state) {
  const UpdateOutcome outcome = Outcome();
  std::string line;
  for (auto _ : state) {
    Responder(json(1211), false, [&](std::string l) {
      line = std::move(l);
    }).ResultText(UpdateResultText(outcome, 41.25));
    benchmark::DoNotOptimize(line);
  }
}
BENCHMARK(BM_ReplyText);

}  // namespace
}  // namespace sigmad::server

BENCHMARK_MAIN();
