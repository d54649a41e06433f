// One connection of `sigmactl load`: it sends its share of the
// session.update requests, closed loop (a window of requests in flight) or
// open loop (each at its intended time, latency counted from then), and
// counts the answers, the errors and the latencies. Its request path builds
// no JSON DOM: the params are serialized before the measured phase and the
// answers are read only as far as their ids (Client::set_skip_results), so
// that the load costs the client less than the server.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "lib/client.h"

namespace sigmad::cli {

using LoadClock = std::chrono::steady_clock;

// One session.update.
struct LoadRequest {
  std::string params_json;  // serialized (client::StepUpdateParams)
  std::size_t factors = 0;
  std::size_t session = 0;  // index
  int step = 0;
};

// How the workers pace their requests.
struct LoadPace {
  int connections = 1;  // workers in all (open-loop sends interleave)
  int pipeline = 1;     // closed loop: requests in flight per connection
  double rate = 0.0;    // open loop: requests/s in all; 0 for closed loop
};

struct WorkerResult {
  std::vector<double> latencies_ms;
  std::uint64_t requests = 0;
  std::uint64_t factors = 0;
  std::uint64_t errors = 0;
  bool time_limited = false;
  std::string first_error;
  LoadClock::time_point last_response{};
  // Session index → poses acknowledged (its updates are answered in order).
  std::unordered_map<std::size_t, int> acknowledged;
};

class LoadWorker {
 public:
  // Worker `index` of pace.connections; `sent` counts the requests sent by
  // all of them (for a progress bar).
  LoadWorker(client::Client client, std::vector<LoadRequest> requests,
             LoadPace pace, int index, std::atomic<std::uint64_t>& sent);

  // Sends until all requests are answered or `limit` passes (answers in
  // flight then are awaited a little longer). A lost connection ends it,
  // what was in flight counted as errors.
  WorkerResult Run(LoadClock::time_point start, LoadClock::time_point limit);

 private:
  struct InFlight {
    LoadClock::time_point intended;
    std::size_t factors = 0;
    std::size_t session = 0;
    int step = 0;
  };

  LoadClock::time_point Intended(LoadClock::time_point start,
                                 std::size_t i) const;
  void SendNext(LoadClock::time_point intended);
  void Error(const std::string& message);
  void Record(const client::Response& r);
  void Loop(LoadClock::time_point start, LoadClock::time_point limit);

  client::Client client_;
  std::vector<LoadRequest> requests_;
  LoadPace pace_;
  int index_;
  std::atomic<std::uint64_t>& sent_;
  std::size_t next_ = 0;
  LoadClock::time_point last_progress_{};
  std::unordered_map<std::uint64_t, InFlight> pending_;  // by request id
  WorkerResult result_;
};

}  // namespace sigmad::cli
