// The figures of `sigmactl load` and their text, CSV and JSON forms.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace sigmad::cli {

// The q-quantile (q in [0, 1]) of sorted values by the nearest-rank method:
// the smallest value with at least q·n values at or below it (q = 0 gives
// the minimum, 1 the maximum). 0 for no values.
double Percentile(const std::vector<double>& sorted, double q);

struct LatencySummary {
  double p50 = 0, p95 = 0, p99 = 0, p999 = 0, max = 0;  // milliseconds
};
// Sorts `latencies_ms` and summarises it.
LatencySummary Summarize(std::vector<double> latencies_ms);

struct LoadReport {
  // The daemon measured: its address, and where it came from: "own" (started
  // for this run and stopped after), "--addr" or "SIGMAD_ADDR".
  std::string daemon;
  std::string daemon_source;
  std::string mode;  // "closed" (pipeline K) or "open" (rate R)
  int sessions = 0;
  int steps = 0;
  int connections = 0;
  int pipeline = 0;
  double rate = 0.0;           // requests/s asked for (open loop)
  std::uint64_t requests = 0;  // answered without error
  std::uint64_t factors = 0;   // in those requests
  std::uint64_t errors = 0;    // error responses and lost requests
  double duration_s = 0.0;
  bool time_limited = false;  // stopped by --duration-limit
  LatencySummary latency_ms;
  std::string train_job;        // id, or empty
  std::string train_job_state;  // at the end
  std::string first_error;      // message of the first error, if any
  // CPU seconds (user + system) spent while the requests ran: the daemon's,
  // from server.stats' cpu_s before and after (empty if either read failed),
  // and this process's own, so a reader sees which side costs more.
  std::optional<double> server_cpu_s;
  double client_cpu_s = 0.0;

  double requests_per_s() const {
    return duration_s > 0 ? static_cast<double>(requests) / duration_s : 0.0;
  }
  double factors_per_s() const {
    return duration_s > 0 ? static_cast<double>(factors) / duration_s : 0.0;
  }
  // CPU microseconds per request answered without an error (`requests`;
  // 0 when there are none). Failed requests cost too, so with errors these
  // overstate the cost of a good one.
  std::optional<double> server_cpu_us_per_request() const {
    if (!server_cpu_s) return std::nullopt;
    return PerRequestUs(*server_cpu_s);
  }
  double client_cpu_us_per_request() const {
    return PerRequestUs(client_cpu_s);
  }
  double PerRequestUs(double cpu_s) const {
    return requests > 0 ? cpu_s * 1e6 / static_cast<double>(requests) : 0.0;
  }
};

// {"requests_per_s", "factors_per_s", "latency_ms": {"p50", "p95", "p99",
// "p999", "max"}, "server_cpu_us_per_request" (null if unknown),
// "client_cpu_us_per_request", "errors", "requests", "duration_s",
// "daemon", "daemon_source", ...settings}.
nlohmann::json LoadReportToJson(const LoadReport& report);
// A header line and one line of values: the settings (mode ... rate,
// daemon, daemon_source), the figures, the two CPU figures last.
std::string LoadReportToCsv(const LoadReport& report);
// For people, redis-benchmark style.
std::string LoadReportToText(const LoadReport& report);
// By --format: "text", "csv" or "json". Throws InvalidArgumentError else.
std::string FormatLoadReport(const LoadReport& report,
                             const std::string& format);

}  // namespace sigmad::cli
