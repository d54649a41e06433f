// TLS settings of the online subcommands: --tls (or SIGMAD_TLS=1), --tls-ca
// (or SIGMAD_TLS_CA; default: the system's CA store), --tls-cert and
// --tls-key (or SIGMAD_TLS_CERT, SIGMAD_TLS_KEY) for a daemon that requires
// client certificates. The server's name is checked against the host of
// --addr.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "lib/tls_options.h"

namespace sigmad::cli {

struct TlsFlags {
  bool tls = false;
  std::string ca_file;
  std::string cert_file;
  std::string key_file;
  bool off = false;  // plain TCP, whatever the environment says
};

void AddTlsFlags(CLI::App* cmd, TlsFlags& flags);
// The flags, completed from the environment. Throws InvalidArgumentError
// for a file flag given with TLS off, or a cert without its key.
client::TlsOptions ResolveTls(const TlsFlags& flags);

}  // namespace sigmad::cli
