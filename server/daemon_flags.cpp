#include "daemon_flags.h"

#include <vector>

namespace sigmad::server {
namespace {

template <std::size_t N>
CLI::IsMember OneOf(const std::array<const char*, N>& names) {
  return CLI::IsMember(std::vector<const char*>(names.begin(), names.end()));
}

void AddListenFlags(CLI::App& app, DaemonOptions::Network& o) {
  app.add_option("--listen", o.listen,
                 "host:port to listen on; port 0 picks a free one")
      ->capture_default_str();
  app.add_option("--port-file", o.port_file,
                 "write the bound port (a decimal line) to this file");
}

void AddDurabilityFlags(CLI::App& app, DaemonOptions::Durability& o) {
  app.add_option("--data-dir", o.data_dir,
                 "data directory (created if missing): one write-ahead log "
                 "of every session's records (wal/), a file per session "
                 "for its snapshot and the records folded out of old WAL "
                 "segments (sessions/), a log per job (jobs/); on start, "
                 "what it holds is replayed")
      ->capture_default_str();
  app.add_option("--fsync", o.fsync,
                 "when an acknowledged request is on stable storage: always "
                 "(fdatasync of the WAL before each reply), batch (group "
                 "commit: one fdatasync of the WAL per round, shared by "
                 "every request of the round), interval (reply once written "
                 "to the OS; the WAL is fdatasynced every "
                 "--fsync-interval-ms: a machine crash loses up to that "
                 "much) or none (written to the OS only: survives a crash "
                 "of the daemon, not of the machine)")
      ->check(OneOf(kFsyncNames))
      ->capture_default_str();
  app.add_option("--fsync-interval-ms", o.fsync_interval_ms,
                 "with --fsync interval: milliseconds between fdatasyncs of "
                 "the WAL")
      ->check(CLI::Range(1, kMaxFsyncIntervalMs))
      ->capture_default_str();
  app.add_option("--wal-segment-bytes", o.wal_segment_bytes,
                 "roll the WAL to a new segment before a record would take "
                 "it past this many bytes; a rolled segment is folded into "
                 "the session files and deleted")
      ->check(CLI::Range(kMinWalSegmentBytes, kMaxWalSegmentBytes))
      ->capture_default_str();
  app.add_option("--compact-records", o.compact_records,
                 "rewrite a session's stored records as one snapshot once "
                 "it holds this many")
      ->check(CLI::Range(kMinCompactRecords, kMaxCompactRecords))
      ->capture_default_str();
  app.add_flag("--in-memory", o.in_memory,
               "store nothing: sessions and jobs are lost when the daemon "
               "stops");
}

void AddThreadFlags(CLI::App& app, DaemonOptions::Threads& o) {
  app.add_option("--io-threads", o.io, "I/O threads")
      ->check(CLI::Range(1, kMaxIoThreads))
      ->capture_default_str();
  app.add_option("--compute-threads", o.compute,
                 "threads of the compute pool serving session updates "
                 "(default: the number of cores)")
      ->check(CLI::Range(1, kMaxComputeThreads))
      ->capture_default_str();
  app.add_option("--job-threads", o.job,
                 "threads of the job pool (learning, gradients)")
      ->check(CLI::Range(1, kMaxJobThreads))
      ->capture_default_str();
}

void AddLoggingFlags(CLI::App& app, DaemonOptions::Logging& o) {
  app.add_option("--log-level", o.level,
                 "trace, debug, info, warn, error, critical or off")
      ->check(OneOf(kLogLevels))
      ->capture_default_str();
}

void AddMemoryFlags(CLI::App& app, DaemonOptions::Memory& o) {
  app.add_option("--max-sessions", o.max_sessions, "open sessions at most")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-memory-bytes", o.max_memory_bytes,
                 "bytes all sessions may hold together (their memory_bytes "
                 "summed); growth past it is refused with -32004 (default: "
                 "half the machine's memory, or of the container's cgroup "
                 "limit when lower; 0: no limit)")
      ->capture_default_str();
  app.add_option("--max-session-bytes", o.max_session_bytes,
                 "bytes one session may hold (its memory_bytes); growth past "
                 "it is refused with -32004 (0: no limit)")
      ->capture_default_str();
  app.add_option("--cache-idle-s", o.cache_idle_s,
                 "seconds without an update after which a session gives back "
                 "its smoother's caches (the linearization of its newest "
                 "factors, update scratch: up to ~80 kB a session); its "
                 "next update rebuilds them (0: keep them)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

void AddConnectionFlags(CLI::App& app, DaemonOptions::Connections& o) {
  app.add_option("--max-connections", o.max_connections,
                 "open connections at most (default: the process's open-file "
                 "limit, ulimit -n, less 32 for the log, session files and "
                 "listener; at most 10000)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-connections-per-peer", o.max_connections_per_peer,
                 "open connections from one IP address at most (0: no "
                 "limit)")
      ->capture_default_str();
  app.add_option("--max-frame-bytes", o.max_frame_bytes,
                 "largest request line in bytes")
      ->check(CLI::Range(kMinFrameBytes, kMaxFrameBytes))
      ->capture_default_str();
  app.add_option("--max-output-bytes", o.max_output_bytes,
                 "queued reply bytes per connection before it is dropped")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-depth", o.max_depth, "JSON nesting depth at most")
      ->check(CLI::Range(kMinDepth, kMaxDepth))
      ->capture_default_str();
  app.add_option("--max-batch", o.max_batch, "requests per batch at most")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

void AddDeadlineFlags(CLI::App& app, DaemonOptions::Connections& o) {
  app.add_option("--hello-timeout-s", o.hello_timeout_s,
                 "seconds a connection has to send hello with the token, "
                 "when one is configured, else its first request, before it "
                 "is closed (0: no limit)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--frame-timeout-s", o.frame_timeout_s,
                 "seconds a request line may take to arrive once its first "
                 "byte has, before the connection is closed (0: no limit)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--idle-timeout-s", o.idle_timeout_s,
                 "seconds a connection may go without a byte either way and "
                 "without a request outstanding before it is closed (0: "
                 "never)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

void AddAccessFlags(CLI::App& app, DaemonOptions::Network& o) {
  app.add_flag("--insecure", o.insecure,
               "allow listening on a non-loopback address without a token");
  app.add_option("--token-file", o.token_file,
                 "file holding the access token (else SIGMAD_TOKEN, else "
                 "the file SIGMAD_TOKEN_FILE names; a token makes hello "
                 "with it required)");
}

void AddTlsFlags(CLI::App& app, TlsFiles& o) {
  app.add_option("--tls-cert", o.cert_file,
                 "PEM certificate chain (the server's first): every "
                 "connection is TLS (1.2 at least), none plain; needs "
                 "--tls-key");
  app.add_option("--tls-key", o.key_file,
                 "PEM private key of --tls-cert (unencrypted)");
  app.add_option("--tls-ca,--tls-client-ca", o.client_ca_file,
                 "PEM CA certificates: every client must present a "
                 "certificate one of them signed (mutual TLS)");
}

}  // namespace

void AddDaemonFlags(CLI::App& app, DaemonOptions& options) {
  AddListenFlags(app, options.network);
  AddDurabilityFlags(app, options.durability);
  AddThreadFlags(app, options.threads);
  AddLoggingFlags(app, options.logging);
  AddMemoryFlags(app, options.memory);
  AddConnectionFlags(app, options.connections);
  AddDeadlineFlags(app, options.connections);
  AddAccessFlags(app, options.network);
  AddTlsFlags(app, options.network.tls);
}

}  // namespace sigmad::server
