// Where the daemon's TLS certificate and key are (--tls-cert, --tls-key,
// --tls-ca, PEM files; server_tls.h loads them). No cert: plain TCP.
#pragma once

#include <string>

namespace sigmad::server {

struct TlsFiles {
  std::string cert_file;       // the certificate chain, the server's first
  std::string key_file;        // its private key (unencrypted)
  std::string client_ca_file;  // empty: clients are not asked for one

  bool enabled() const { return !cert_file.empty(); }
};

}  // namespace sigmad::server
