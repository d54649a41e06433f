// Connection settings of the online subcommands: --addr (or SIGMAD_ADDR,
// default 127.0.0.1:7474; a comma-separated list names replicas, see
// cli/daemon/replicas.h), --timeout; the token comes from SIGMAD_TOKEN only
// (never a command-line argument, which other users can read); TLS from
// --tls and its files (cli/daemon/tls_flags.h).
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/daemon/tls_flags.h"
#include "lib/client.h"

namespace sigmad::cli {

struct ConnectionFlags {
  std::string addr;         // empty: SIGMAD_ADDR, else the default
  double timeout_s = 30.0;  // connect and per-read deadline
  TlsFlags tls;
};

void AddConnectionFlags(CLI::App* cmd, ConnectionFlags& flags);
// The flag, else SIGMAD_ADDR, else client::kDefaultAddress.
std::string ResolveAddress(const std::string& flag);
// True if an address was given by flag or SIGMAD_ADDR.
bool AddressGiven(const std::string& flag);
// SIGMAD_TOKEN, or empty.
std::string TokenFromEnvironment();
// Hello with the token from the environment; returns its result. A refused
// hello (-32003) throws the daemon's message with what to set:
// SIGMAD_TOKEN, or SIGMAD_TOKEN_FILE.
nlohmann::json SayHello(client::Client& c);
// Connects to `address` (one daemon) with the flags' timeout and TLS.
client::Client Connect(const std::string& address,
                       const ConnectionFlags& flags);
// Connects and says hello (SayHello); *hello gets hello's result.
client::Client OpenClient(const ConnectionFlags& flags,
                          nlohmann::json* hello = nullptr);
// One JSON document on stdout.
void PrintJson(const nlohmann::json& j);
// A number or string for people: numbers with 4 significant digits.
std::string Human(const nlohmann::json& j);

}  // namespace sigmad::cli
