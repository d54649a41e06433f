// The TCP transport: an Asio acceptor, one reader and one writer coroutine
// per connection (NDJSON frames in, response lines out), run by a few I/O
// threads that do no solver work. Graceful stop on SIGTERM/SIGINT or
// Stop(): stop accepting, finish the writes in flight (frames read from then
// on are answered -32005 busy), return from Run(). Accepted sockets get
// TCP_NODELAY and TCP keepalive; hello, per-frame and idle deadlines run as
// timers on each connection's strand (tcp_connection.h). With TLS files
// (tls_files.h) every connection is TLS: no plaintext on that listener.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "service.h"
#include "sigmad/proto/dispatcher.h"
#include "tls_files.h"

namespace sigmad::server {

struct TcpServerOptions {
  std::string listen = "127.0.0.1:7474";  // host:port, port 0 = any
  std::string port_file;                  // the bound port is written here
  int io_threads = 2;
  std::size_t max_connections = 256;
  std::size_t max_connections_per_peer = 64;  // per IP address; 0: none
  std::size_t max_frame_bytes = 1 << 20;
  std::size_t max_output_bytes = 64u << 20;  // queued per connection
  // Deadlines in seconds, 0 = none. Each ends the connection with an error
  // line (id null) saying which limit it hit.
  // From the connect: a hello with the token when the dispatcher requires
  // hello (a token is configured), -32003; else a first request, -32004.
  int hello_timeout_s = 10;
  // A whole request line, from its first byte (slowloris): -32004.
  int frame_timeout_s = 30;
  // No byte read, no request outstanding and nothing written: -32004.
  int idle_timeout_s = 600;
  bool handle_signals = true;
  TlsFiles tls;  // no cert: plain TCP
};

class ServerTls;

// The TLS context of `files` (server_tls.h), loaded before the daemon's
// recovery so that bad files stop it at once. Throws IoError naming the
// flag and file. Here so that the daemon's main needs no Asio.
std::shared_ptr<ServerTls> LoadServerTls(const TlsFiles& files);
// For the log: "off", "on", or "on, client certificates required".
std::string DescribeTls(const ServerTls* tls);

class TcpServer {
 public:
  // `tls`: the context options.tls names, loaded already (ServerTls::Load);
  // null: loaded here when options.tls names one. Throws IoError when the
  // files cannot be used.
  TcpServer(const TcpServerOptions& options, Dispatcher& dispatcher,
            Service& service, std::shared_ptr<ServerTls> tls = nullptr);
  ~TcpServer();
  TcpServer(const TcpServer&) = delete;
  TcpServer& operator=(const TcpServer&) = delete;

  // Binds and listens, writes the port file. Throws IoError.
  void Start();
  std::uint16_t port() const;
  // Serves until stopped; returns when the connections are drained.
  void Run();
  // Thread-safe; graceful.
  void Stop();

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace sigmad::server
