#include "cli/load/load_report.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "sigmad/error.h"

namespace sigmad::cli {

double Percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const double n = static_cast<double>(sorted.size());
  const double rank = std::ceil(std::clamp(q, 0.0, 1.0) * n);
  const std::size_t index = rank < 1.0 ? 0 : static_cast<std::size_t>(rank) - 1;
  return sorted[std::min(index, sorted.size() - 1)];
}

LatencySummary Summarize(std::vector<double> latencies_ms) {
  std::sort(latencies_ms.begin(), latencies_ms.end());
  LatencySummary s;
  s.p50 = Percentile(latencies_ms, 0.50);
  s.p95 = Percentile(latencies_ms, 0.95);
  s.p99 = Percentile(latencies_ms, 0.99);
  s.p999 = Percentile(latencies_ms, 0.999);
  s.max = latencies_ms.empty() ? 0.0 : latencies_ms.back();
  return s;
}

nlohmann::json LoadReportToJson(const LoadReport& r) {
  const std::optional<double> server_cpu = r.server_cpu_us_per_request();
  nlohmann::json j = {
      {"requests_per_s", r.requests_per_s()},
      {"factors_per_s", r.factors_per_s()},
      {"latency_ms",
       {{"p50", r.latency_ms.p50},
        {"p95", r.latency_ms.p95},
        {"p99", r.latency_ms.p99},
        {"p999", r.latency_ms.p999},
        {"max", r.latency_ms.max}}},
      {"server_cpu_us_per_request",
       server_cpu ? nlohmann::json(*server_cpu) : nullptr},
      {"client_cpu_us_per_request", r.client_cpu_us_per_request()},
      {"errors", r.errors},
      {"requests", r.requests},
      {"factors", r.factors},
      {"duration_s", r.duration_s},
      {"time_limited", r.time_limited},
      {"daemon", r.daemon},
      {"daemon_source", r.daemon_source},
      {"mode", r.mode},
      {"sessions", r.sessions},
      {"steps", r.steps},
      {"connections", r.connections}};
  if (r.mode == "open") {
    j["rate"] = r.rate;
  } else {
    j["pipeline"] = r.pipeline;
  }
  if (!r.train_job.empty()) {
    j["train_job"] = {{"job", r.train_job}, {"state", r.train_job_state}};
  }
  if (!r.first_error.empty()) j["first_error"] = r.first_error;
  return j;
}

std::string LoadReportToCsv(const LoadReport& r) {
  std::ostringstream out;
  out << "mode,sessions,steps,connections,pipeline,rate,daemon,"
         "daemon_source,requests,factors,errors,duration_s,requests_per_s,"
         "factors_per_s,p50_ms,p95_ms,p99_ms,p999_ms,max_ms,"
         "server_cpu_us_per_request,client_cpu_us_per_request\n";
  out << std::setprecision(6) << r.mode << "," << r.sessions << "," << r.steps
      << "," << r.connections << "," << r.pipeline << "," << r.rate << ","
      << r.daemon << "," << r.daemon_source << "," << r.requests << ","
      << r.factors << "," << r.errors << "," << r.duration_s << ","
      << r.requests_per_s() << "," << r.factors_per_s() << ","
      << r.latency_ms.p50 << "," << r.latency_ms.p95 << "," << r.latency_ms.p99
      << "," << r.latency_ms.p999 << "," << r.latency_ms.max << ",";
  // Unknown is an empty field.
  if (const auto server = r.server_cpu_us_per_request()) out << *server;
  out << "," << r.client_cpu_us_per_request() << "\n";
  return out.str();
}

namespace {

// Which daemon was measured, in words.
std::string DaemonText(const std::string& source) {
  if (source == "own") return "its own, started for this run";
  if (source.empty()) return "unknown";
  return "the daemon at the address from " + source;
}

}  // namespace

std::string LoadReportToText(const LoadReport& r) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3);
  out << "====== session.update ======\n"
      << "  daemon " << r.daemon << ": " << DaemonText(r.daemon_source) << "\n"
      << "  " << r.requests << " requests (" << r.factors << " factors) in "
      << r.duration_s << " s" << (r.time_limited ? " (duration limit)" : "")
      << "\n"
      << "  " << r.sessions << " sessions x " << r.steps << " steps over "
      << r.connections << " connections, ";
  if (r.mode == "open") {
    out << "open loop at " << r.rate << " requests/s\n";
  } else {
    out << "closed loop, " << r.pipeline << " in flight per connection\n";
  }
  out << "  errors: " << r.errors;
  if (!r.first_error.empty()) out << " (first: " << r.first_error << ")";
  out << "\n\n"
      << "  throughput: " << std::setprecision(1) << r.requests_per_s()
      << " requests/s, " << r.factors_per_s() << " factors/s\n"
      << std::setprecision(3) << "  latency (ms): p50 " << r.latency_ms.p50
      << "  p95 " << r.latency_ms.p95 << "  p99 " << r.latency_ms.p99
      << "  p99.9 " << r.latency_ms.p999 << "  max " << r.latency_ms.max << "\n"
      << std::setprecision(1) << "  cpu per request (us): server ";
  if (const auto server = r.server_cpu_us_per_request()) {
    out << *server;
  } else {
    out << "unknown";
  }
  out << "  client " << r.client_cpu_us_per_request() << "\n";
  if (!r.train_job.empty()) {
    out << "  training job " << r.train_job << ": " << r.train_job_state
        << "\n";
  }
  return out.str();
}

std::string FormatLoadReport(const LoadReport& report,
                             const std::string& format) {
  if (format == "text") return LoadReportToText(report);
  if (format == "csv") return LoadReportToCsv(report);
  if (format == "json") return LoadReportToJson(report).dump() + "\n";
  throw InvalidArgumentError("--format must be text, csv or json, got '" +
                             format + "'");
}

}  // namespace sigmad::cli
