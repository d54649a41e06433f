// `sigmactl load`: a load generator in the manner of redis-benchmark. N
// sessions each stream a generated nav2d trajectory, one pose and its
// factors per session.update, over M connections, closed loop (K requests
// in flight per connection) or open loop (R requests/s in all, latency from
// the intended send time), optionally beside a training job; it reports
// throughput, latency percentiles and the CPU time per request of the
// daemon (server.stats' cpu_s) and of itself, as text, CSV or JSON.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace sigmad::cli {

void AddLoadCommand(CLI::App& app, std::function<int()>& run);

}  // namespace sigmad::cli
