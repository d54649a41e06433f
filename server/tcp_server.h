// The TCP transport: an Asio acceptor, one reader and one writer coroutine
// per connection (NDJSON frames in, response lines out), run by a few I/O
// threads that do no solver work. Graceful stop on SIGTERM/SIGINT or
// Stop(): stop accepting, finish the writes in flight, return from Run().
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "service.h"
#include "sigmad/proto/dispatcher.h"

namespace sigmad::server {

struct TcpServerOptions {
  std::string listen = "127.0.0.1:7474";  // host:port, port 0 = any
  std::string port_file;                  // the bound port is written here
  int io_threads = 2;
  std::size_t max_connections = 256;
  std::size_t max_frame_bytes = 1 << 20;
  std::size_t max_output_bytes = 64u << 20;  // queued per connection
  bool handle_signals = true;
};

class TcpServer {
 public:
  TcpServer(const TcpServerOptions& options, Dispatcher& dispatcher,
            Service& service);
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
