// sigmad: the daemon. Flags, logging, then the service on a TCP transport
// until SIGTERM/SIGINT or server.shutdown.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "daemon_flags.h"
#include "daemon_options.h"
#include "service.h"
#include "sigmad/proto/dispatcher.h"
#include "tcp_server.h"

namespace {

using sigmad::server::DaemonOptions;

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

void StartLogging(const DaemonOptions::Logging& o) {
  auto logger = spdlog::stderr_color_mt("sigmad");
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::from_str(o.level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");
}

// The access token (empty: none), from --token-file, else SIGMAD_TOKEN,
// else the file SIGMAD_TOKEN_FILE names (what a container's secret and
// its health check can both read); nullopt, said why, when a file given
// cannot be read or is empty.
std::optional<std::string> ReadToken(const DaemonOptions::Network& o) {
  std::string token_file = o.token_file;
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
      return std::nullopt;
    }
    std::stringstream text;
    text << in.rdbuf();
    std::string token = Trim(text.str());
    if (token.empty()) {
      spdlog::critical("--token-file {} is empty", token_file);
      return std::nullopt;
    }
    return token;
  }
  if (const char* env = std::getenv("SIGMAD_TOKEN")) return Trim(env);
  return std::string();
}

// Whether the daemon may listen where it is told with `token`: anywhere
// with one, else on loopback only unless --insecure (said why when not).
bool AccessAllowed(const DaemonOptions::Network& o, const std::string& token) {
  if (!token.empty() && !o.tls.enabled() && !IsLoopbackListen(o.listen)) {
    spdlog::warn(
        "listening on {} without TLS: the token and every request travel in "
        "clear; give --tls-cert and --tls-key",
        o.listen);
  }
  if (!token.empty() || o.insecure || IsLoopbackListen(o.listen)) return true;
  spdlog::critical(
      "refusing to listen on {} without a token: anyone who can reach it "
      "could drive the daemon. Set SIGMAD_TOKEN or --token-file, listen on "
      "127.0.0.1, or pass --insecure",
      o.listen);
  return false;
}

// Recovers what the data directory holds, then serves until stopped: the
// exit status.
int Serve(const DaemonOptions& options, const std::string& token) {
  const DaemonOptions::Durability& durability = options.durability;
  const sigmad::server::TcpServerOptions tcp = options.Transport();
  try {
    // Before the recovery, which may take a while: bad files fail at once.
    std::shared_ptr<sigmad::server::ServerTls> tls;
    if (tcp.tls.enabled()) tls = sigmad::server::LoadServerTls(tcp.tls);
    sigmad::server::Service service(options.Service(token));
    const sigmad::server::RecoverySummary recovered = service.Recover();
    if (!durability.in_memory) {
      spdlog::info(
          "data_dir={} fsync={}: recovered {} sessions ({} poses) and {} "
          "jobs ({} interrupted) in {:.3f} s; {} torn tails dropped, {} "
          "quarantined, {} session logs migrated to the WAL format",
          durability.data_dir, durability.fsync, recovered.sessions,
          recovered.poses, recovered.jobs, recovered.interrupted_jobs,
          recovered.seconds, recovered.torn_tails, recovered.quarantined.size(),
          recovered.migrated);
    }
    sigmad::Dispatcher dispatcher(options.Dispatch(!token.empty()));
    service.Register(dispatcher);
    sigmad::server::TcpServer server(tcp, dispatcher, service, tls);
    server.Start();
    spdlog::info(
        "sigmad {} ready: compute_threads={} job_threads={} io_threads={} "
        "token={}{} store={}",
        sigmad::server::kServerVersion, options.threads.compute,
        options.threads.job, tcp.io_threads,
        token.empty() ? "none" : "required",
        tls ? " tls=" + sigmad::server::DescribeTls(tls.get()) : "",
        durability.in_memory
            ? std::string("in memory")
            : durability.data_dir + " fsync=" + durability.fsync);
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(kDescription, "sigmad");
  app.set_version_flag("--version",
                       std::string("sigmad ") + sigmad::server::kServerVersion);
  DaemonOptions options;
  sigmad::server::AddDaemonFlags(app, options);
  CLI11_PARSE(app, argc, argv);

  StartLogging(options.logging);
  if (const std::string problem = options.Validate(); !problem.empty()) {
    spdlog::critical("{}", problem);
    return 2;
  }
  const std::optional<std::string> token = ReadToken(options.network);
  if (!token || !AccessAllowed(options.network, *token)) return 2;
  return Serve(options, *token);
}
