// What sigmad runs with: its flags grouped by concern, with the flags'
// defaults (daemon_flags.h registers them; the token is read apart, from
// the environment or a file, never from the command line).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "service.h"
#include "sigmad/proto/dispatcher.h"
#include "tcp_server.h"

namespace sigmad::server {

// The ranges of the flags' values: CLI11 checks them as it parses
// (daemon_flags.cpp), Validate() checks them of options made otherwise.
inline constexpr int kMaxIoThreads = 256;
inline constexpr int kMaxComputeThreads = 1024;
inline constexpr int kMaxJobThreads = 256;
inline constexpr int kMaxFsyncIntervalMs = 60000;
inline constexpr std::uint64_t kMinWalSegmentBytes = 4096;
inline constexpr std::uint64_t kMaxWalSegmentBytes = std::uint64_t{1} << 40;
inline constexpr std::size_t kMinCompactRecords = 2;
inline constexpr std::size_t kMaxCompactRecords = std::size_t{1} << 40;
inline constexpr std::size_t kMinFrameBytes = 64;
inline constexpr std::size_t kMaxFrameBytes = std::size_t{1} << 30;
inline constexpr int kMinDepth = 2;
inline constexpr int kMaxDepth = 1000;
inline constexpr std::array<const char*, 4> kFsyncNames = {"always", "batch",
                                                           "interval", "none"};
inline constexpr std::array<const char*, 7> kLogLevels = {
    "trace", "debug", "info", "warn", "error", "critical", "off"};

// The cores of the machine (at least 1).
int DefaultComputeThreads();
// Half the memory we may use (the machine's, or the cgroup's limit): the
// sessions' own count leaves out the allocator's overhead and the jobs, so
// the process stays well below it.
std::size_t DefaultMaxMemoryBytes();

// File descriptors kept for the write-ahead log, session files and the
// listener when --max-connections is sized from the process's limit.
inline constexpr std::size_t kReservedDescriptors = 32;
// The default --max-connections at most (Redis's default client limit).
inline constexpr std::size_t kMaxDefaultConnections = 10000;
// The soft RLIMIT_NOFILE less kReservedDescriptors, within 1 and
// kMaxDefaultConnections (256 when the limit cannot be read).
std::size_t DefaultMaxConnections();

struct DaemonOptions {
  // Where it listens, and who may talk to it.
  struct Network {
    std::string listen = "127.0.0.1:7474";  // host:port, port 0 = any
    std::string port_file;                  // the bound port is written here
    // The token's file; else SIGMAD_TOKEN, else the file SIGMAD_TOKEN_FILE
    // names.
    std::string token_file;
    bool insecure = false;  // a non-loopback address without a token
    // PEM files: with a cert every connection is TLS; with a client CA,
    // clients must present a certificate it signed.
    TlsFiles tls;
  };
  // What is stored, and when it is on stable storage.
  struct Durability {
    std::string data_dir = "./sigmad-data";
    bool in_memory = false;  // store nothing
    std::string fsync = "batch";
    int fsync_interval_ms = 1000;
    std::uint64_t wal_segment_bytes = std::uint64_t{64} << 20;
    std::size_t compact_records = 10000;
  };
  struct Threads {
    int io = 2;
    int compute = DefaultComputeThreads();
    int job = 1;
  };
  // What the sessions may hold (0: no limit).
  struct Memory {
    std::size_t max_sessions = 10000;
    std::size_t max_memory_bytes = DefaultMaxMemoryBytes();
    std::size_t max_session_bytes = 0;
    int cache_idle_s = 30;  // 0: caches are kept
  };
  // What a connection may send and queue, and its deadlines (0: none).
  struct Connections {
    std::size_t max_connections = DefaultMaxConnections();
    std::size_t max_connections_per_peer = 64;  // per IP address; 0: none
    std::size_t max_frame_bytes = 1 << 20;
    std::size_t max_output_bytes = 64u << 20;
    int max_depth = 64;
    std::size_t max_batch = 1000;
    int hello_timeout_s = 10;
    int frame_timeout_s = 30;
    int idle_timeout_s = 600;
  };
  struct Logging {
    std::string level = "info";
  };

  Network network;
  Durability durability;
  Threads threads;
  Memory memory;
  Connections connections;
  Logging logging;

  // Empty when every value is in its flag's range and the TLS files come
  // as a pair (a cert with its key), else what is wrong.
  std::string Validate() const;

  TcpServerOptions Transport() const;
  // `token`: the access token (empty: none).
  ServiceOptions Service(const std::string& token) const;
  DispatcherOptions Dispatch(bool require_hello) const;
};

}  // namespace sigmad::server
