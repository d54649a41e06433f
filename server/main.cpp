// sigmad: the daemon. Flags, logging, then the service on a TCP transport
// until SIGTERM/SIGINT or server.shutdown.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>

#include "process_memory.h"
#include "service.h"
#include "sigmad/proto/dispatcher.h"
#include "tcp_server.h"

namespace {

constexpr const char* kDescription =
    "sigmad: learns the noise covariances of factor-graph state estimators "
    "with an incremental smoother in the loop, served over TCP as JSON-RPC "
    "2.0, one JSON object per line (proto-json/PROTOCOL.md).\n\n"
    "Example:\n"
    "  SIGMAD_TOKEN=secret sigmad --listen 127.0.0.1:7474 --io-threads 2\n"
    "  printf '{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"hello\","
    "\"params\":{\"protocol\":1,\"token\":\"secret\"}}\\n' | nc 127.0.0.1 "
    "7474\n\n"
    "The token comes from SIGMAD_TOKEN, --token-file or the file "
    "SIGMAD_TOKEN_FILE names, never from the "
    "command line. Without one, any local client is served.";

std::string Trim(std::string s) {
  // Whitespace around the token is never part of it (sigmactl drops it
  // the same way when it reads SIGMAD_TOKEN_FILE).
  const std::size_t begin = s.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return {};
  return s.substr(begin, s.find_last_not_of(" \t\r\n") - begin + 1);
}

// True when `listen` ("host:port") names a loopback host: 127.0.0.0/8,
// ::1 or localhost.
bool IsLoopbackListen(const std::string& listen) {
  const std::size_t colon = listen.rfind(':');
  std::string host =
      colon == std::string::npos ? listen : listen.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(kDescription, "sigmad");
  app.set_version_flag("--version",
                       std::string("sigmad ") + sigmad::server::kServerVersion);
  sigmad::server::TcpServerOptions tcp;
  sigmad::server::ServiceOptions service_options;
  std::string data_dir = "./sigmad-data";
  std::string log_level = "info";
  std::string token_file;
  int compute_threads =
      static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  int max_depth = 64;
  std::size_t max_batch = 1000;

  app.add_option("--listen", tcp.listen,
                 "host:port to listen on; port 0 picks a free one")
      ->capture_default_str();
  app.add_option("--port-file", tcp.port_file,
                 "write the bound port (a decimal line) to this file");
  app.add_option("--data-dir", data_dir,
                 "data directory (created if missing): one write-ahead log "
                 "of every session's records (wal/), a file per session "
                 "for its snapshot and the records folded out of old WAL "
                 "segments (sessions/), a log per job (jobs/); on start, "
                 "what it holds is replayed")
      ->capture_default_str();
  std::string fsync = "batch";
  app.add_option("--fsync", fsync,
                 "when an acknowledged request is on stable storage: always "
                 "(fdatasync of the WAL before each reply), batch (group "
                 "commit: one fdatasync of the WAL per round, shared by "
                 "every request of the round), interval (reply once written "
                 "to the OS; the WAL is fdatasynced every "
                 "--fsync-interval-ms: a machine crash loses up to that "
                 "much) or none (written to the OS only: survives a crash "
                 "of the daemon, not of the machine)")
      ->check(CLI::IsMember({"always", "batch", "interval", "none"}))
      ->capture_default_str();
  app.add_option("--fsync-interval-ms", service_options.store.fsync_interval_ms,
                 "with --fsync interval: milliseconds between fdatasyncs of "
                 "the WAL")
      ->check(CLI::Range(1, 60000))
      ->capture_default_str();
  app.add_option("--wal-segment-bytes", service_options.store.segment_bytes,
                 "roll the WAL to a new segment before a record would take "
                 "it past this many bytes; a rolled segment is folded into "
                 "the session files and deleted")
      ->check(CLI::Range(std::uint64_t{4096}, std::uint64_t{1} << 40))
      ->capture_default_str();
  app.add_option("--compact-records", service_options.store.compact_records,
                 "rewrite a session's stored records as one snapshot once "
                 "it holds this many")
      ->check(CLI::Range(std::size_t{2}, std::size_t{1} << 40))
      ->capture_default_str();
  bool in_memory = false;
  app.add_flag("--in-memory", in_memory,
               "store nothing: sessions and jobs are lost when the daemon "
               "stops");
  app.add_option("--io-threads", tcp.io_threads, "I/O threads")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--compute-threads", compute_threads,
                 "threads of the compute pool serving session updates "
                 "(default: the number of cores)")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app.add_option("--job-threads", service_options.job_threads,
                 "threads of the job pool (learning, gradients)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--log-level", log_level,
                 "trace, debug, info, warn, error, critical or off")
      ->check(CLI::IsMember(
          {"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  app.add_option("--max-sessions", service_options.max_sessions,
                 "open sessions at most")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  // Half the memory we may use (the machine's, or the cgroup's limit): the
  // sessions' own count leaves out the allocator's overhead and the jobs,
  // so the process stays well below it.
  service_options.memory.max_total_bytes =
      sigmad::server::PhysicalMemoryBytes() / 2;
  app.add_option("--max-memory-bytes", service_options.memory.max_total_bytes,
                 "bytes all sessions may hold together (their memory_bytes "
                 "summed); growth past it is refused with -32004 (default: "
                 "half the machine's memory, or of the container's cgroup "
                 "limit when lower; 0: no limit)")
      ->capture_default_str();
  app.add_option("--max-session-bytes",
                 service_options.memory.max_session_bytes,
                 "bytes one session may hold (its memory_bytes); growth past "
                 "it is refused with -32004 (0: no limit)")
      ->capture_default_str();
  app.add_option("--cache-idle-s", service_options.cache_idle_s,
                 "seconds without an update after which a session gives back "
                 "its smoother's caches (the linearization of its newest "
                 "factors, update scratch: up to ~80 kB a session); its "
                 "next update rebuilds them (0: keep them)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--max-connections", tcp.max_connections,
                 "open connections at most")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-frame-bytes", tcp.max_frame_bytes,
                 "largest request line in bytes")
      ->check(CLI::Range(std::size_t{64}, std::size_t{1} << 30))
      ->capture_default_str();
  app.add_option("--max-output-bytes", tcp.max_output_bytes,
                 "queued reply bytes per connection before it is dropped")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-depth", max_depth, "JSON nesting depth at most")
      ->check(CLI::Range(2, 1000))
      ->capture_default_str();
  app.add_option("--max-batch", max_batch, "requests per batch at most")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--hello-timeout-s", tcp.hello_timeout_s,
                 "seconds a connection has to send hello with the token, "
                 "when one is configured, before it is closed (0: no limit)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--frame-timeout-s", tcp.frame_timeout_s,
                 "seconds a request line may take to arrive once its first "
                 "byte has, before the connection is closed (0: no limit)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--idle-timeout-s", tcp.idle_timeout_s,
                 "seconds a connection may go without a byte either way and "
                 "without a request outstanding before it is closed (0: "
                 "never)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  bool insecure = false;
  app.add_flag("--insecure", insecure,
               "allow listening on a non-loopback address without a token");
  app.add_option("--token-file", token_file,
                 "file holding the access token (else SIGMAD_TOKEN, else "
                 "the file SIGMAD_TOKEN_FILE names; a token makes hello "
                 "with it required)");
  CLI11_PARSE(app, argc, argv);

  auto logger = spdlog::stderr_color_mt("sigmad");
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");

  std::string token;
  // --token-file, else SIGMAD_TOKEN, else the file SIGMAD_TOKEN_FILE names
  // (what a container's secret and its health check can both read).
  const char* token_file_env = std::getenv("SIGMAD_TOKEN_FILE");
  const char* token_env = std::getenv("SIGMAD_TOKEN");
  if (token_file.empty() && (token_env == nullptr || *token_env == '\0') &&
      token_file_env != nullptr && *token_file_env != '\0') {
    token_file = token_file_env;
  }
  if (!token_file.empty()) {
    std::ifstream in(token_file);
    if (!in) {
      spdlog::critical("cannot read --token-file {}", token_file);
      return 2;
    }
    std::stringstream text;
    text << in.rdbuf();
    token = Trim(text.str());
    if (token.empty()) {
      spdlog::critical("--token-file {} is empty", token_file);
      return 2;
    }
  } else if (const char* env = std::getenv("SIGMAD_TOKEN")) {
    token = Trim(env);
  }

  if (token.empty() && !insecure && !IsLoopbackListen(tcp.listen)) {
    spdlog::critical(
        "refusing to listen on {} without a token: anyone who can reach it "
        "could drive the daemon. Set SIGMAD_TOKEN or --token-file, listen on "
        "127.0.0.1, or pass --insecure",
        tcp.listen);
    return 2;
  }

  if (!in_memory) {
    service_options.store.dir = data_dir;
    service_options.store.fsync = *sigmad::server::ParseFsyncPolicy(fsync);
  }

  service_options.compute_threads = compute_threads;
  service_options.token = token;
  service_options.max_frame_bytes = tcp.max_frame_bytes;
  service_options.max_depth = max_depth;
  service_options.max_connections = tcp.max_connections;
  service_options.max_batch = max_batch;
  service_options.hello_timeout_s = tcp.hello_timeout_s;
  service_options.frame_timeout_s = tcp.frame_timeout_s;
  service_options.idle_timeout_s = tcp.idle_timeout_s;

  try {
    sigmad::server::Service service(service_options);
    const sigmad::server::RecoverySummary recovered = service.Recover();
    if (!in_memory) {
      spdlog::info(
          "data_dir={} fsync={}: recovered {} sessions ({} poses) and {} "
          "jobs ({} interrupted) in {:.3f} s; {} torn tails dropped, {} "
          "quarantined, {} session logs migrated to the WAL format",
          data_dir, fsync, recovered.sessions, recovered.poses, recovered.jobs,
          recovered.interrupted_jobs, recovered.seconds, recovered.torn_tails,
          recovered.quarantined.size(), recovered.migrated);
    }
    sigmad::DispatcherOptions dispatch;
    dispatch.max_depth = max_depth;
    dispatch.max_batch = max_batch;
    dispatch.require_hello = !token.empty();
    sigmad::Dispatcher dispatcher(dispatch);
    service.Register(dispatcher);
    sigmad::server::TcpServer server(tcp, dispatcher, service);
    server.Start();
    spdlog::info(
        "sigmad {} ready: compute_threads={} job_threads={} io_threads={} "
        "token={} store={}",
        sigmad::server::kServerVersion, compute_threads,
        service_options.job_threads, tcp.io_threads,
        token.empty() ? "none" : "required",
        in_memory ? std::string("in memory") : data_dir + " fsync=" + fsync);
    server.Run();
    service.Stop();
    spdlog::info("stopped");
  } catch (const std::exception& e) {
    spdlog::critical("{}", e.what());
    spdlog::shutdown();
    return 1;
  }
  spdlog::shutdown();
  return 0;
}
