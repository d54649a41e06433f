// TLS to the daemon (its --tls-cert): the server's certificate checked
// against the system's CA store or `ca_file`, and its name against the host
// connected to (SNI set to it); `cert_file` and `key_file` for a daemon that
// requires client certificates (--tls-ca).
#pragma once

#include <string>

namespace sigmad::client {

struct TlsOptions {
  bool enabled = false;
  std::string ca_file;    // PEM CAs; empty: the system's store
  std::string cert_file;  // PEM client certificate chain (mutual TLS)
  std::string key_file;   // its private key

  // Empty, else what is wrong (a cert without its key, a file with TLS off).
  std::string Validate() const;
};

}  // namespace sigmad::client
