// The daemon's TLS context (--tls-cert, --tls-key, --tls-ca): TLS 1.2
// at least, no compression, OpenSSL's default ciphers; with a client CA,
// every client must present a certificate it signed (mutual TLS). Loaded
// once at start; every connection's session is made from it.
#pragma once

#include <memory>
#include <string>

#include "connection_stream.h"
#include "tls_files.h"

namespace sigmad::server {

class ServerTls {
 public:
  // Throws IoError naming the flag and file that cannot be read or used.
  static std::shared_ptr<ServerTls> Load(const TlsFiles& files);

  asio::ssl::context& context() { return context_; }
  bool verifies_clients() const { return verifies_clients_; }

 private:
  ServerTls();

  asio::ssl::context context_;
  bool verifies_clients_ = false;
};

// Why a TLS handshake failed, for the log: OpenSSL's reason (with the
// certificate check's, from `ssl`, when that failed), and a hint when the
// bytes were not TLS at all (a plain-TCP client).
std::string TlsFailure(const boost::system::error_code& error, SSL* ssl);

}  // namespace sigmad::server
