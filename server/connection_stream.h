// What a connection (tcp_connection.h) reads from and writes to: the
// accepted TCP socket, or a TLS session over it (server_tls.h). One code
// path for both: the connection's reader and writer call these and never
// ask which it is, but for the log lines.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "asio.h"  // first: <utility> before Asio
// clang-format off
#include <boost/asio/ssl.hpp>  // the transport only: it links OpenSSL
// clang-format on

namespace sigmad::server {

class ConnectionStream {
 public:
  using Tcp = asio::ip::tcp;

  // With `tls` (the server's context, which outlives the stream), every
  // byte goes through a TLS session; Handshake() must complete first.
  ConnectionStream(Tcp::socket socket, asio::ssl::context* tls);
  ConnectionStream(const ConnectionStream&) = delete;
  ConnectionStream& operator=(const ConnectionStream&) = delete;

  bool tls() const { return tls_.has_value(); }
  // The TCP layer (the peer's address, socket options).
  Tcp::socket& socket() { return socket_; }
  // The TLS session's OpenSSL object; null for plain TCP.
  SSL* tls_session() { return tls_ ? tls_->native_handle() : nullptr; }

  // The server's side of the TLS handshake; at once for plain TCP.
  asio::awaitable<void> Handshake(boost::system::error_code& error);
  asio::awaitable<std::size_t> ReadSome(asio::mutable_buffer buffer,
                                        boost::system::error_code& error);
  // The whole of `buffers`.
  asio::awaitable<void> Write(const std::vector<asio::const_buffer>& buffers,
                              boost::system::error_code& error);

  // Ends our side of the byte stream (a TCP FIN: a reply line is whole, so
  // the TLS peer needs no close_notify to know it has everything).
  void ShutdownSend();
  // Both directions, then the descriptor.
  void ShutdownAndClose();
  void Close();
  // Aborts the operations under way.
  void Cancel();

 private:
  Tcp::socket socket_;
  std::optional<asio::ssl::stream<Tcp::socket&>> tls_;
};

}  // namespace sigmad::server
