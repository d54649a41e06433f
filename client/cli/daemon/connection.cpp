#include "cli/daemon/connection.h"

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "lib/address.h"
#include "sigmad/error.h"
#include "sigmad/proto/rpc_error.h"

namespace sigmad::cli {

void AddConnectionFlags(CLI::App* cmd, ConnectionFlags& flags) {
  cmd->add_option("--addr", flags.addr,
                  "Daemon address host:port, or replicas a:7474,b:7474,... "
                  "(default: SIGMAD_ADDR, else " +
                      std::string(client::kDefaultAddress) + ")");
  cmd->add_option("--timeout", flags.timeout_s,
                  "Seconds to wait to connect and for each response")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  AddTlsFlags(cmd, flags.tls);
}

std::string ResolveAddress(const std::string& flag) {
  if (!flag.empty()) return flag;
  const char* env = std::getenv("SIGMAD_ADDR");
  if (env != nullptr && *env != '\0') return env;
  return client::kDefaultAddress;
}

bool AddressGiven(const std::string& flag) {
  const char* env = std::getenv("SIGMAD_ADDR");
  return !flag.empty() || (env != nullptr && *env != '\0');
}

std::string TokenFromEnvironment() {
  const char* env = std::getenv("SIGMAD_TOKEN");
  if (env != nullptr && *env != '\0') return env;
  // The daemon's secret file (a container's /run/secrets/...), as sigmad
  // reads it: whitespace around the token is dropped.
  const char* file = std::getenv("SIGMAD_TOKEN_FILE");
  if (file == nullptr || *file == '\0') return "";
  std::ifstream in(file);
  if (!in) {
    throw IoError(std::string("cannot read SIGMAD_TOKEN_FILE ") + file);
  }
  std::stringstream text;
  text << in.rdbuf();
  std::string token = text.str();
  const std::size_t begin = token.find_first_not_of(" \t\r\n");
  const std::size_t end = token.find_last_not_of(" \t\r\n");
  return begin == std::string::npos ? "" : token.substr(begin, end - begin + 1);
}

namespace {

// What a CLI user does about a refused hello: where sigmactl takes the
// token from.
std::string TokenHint(const std::string& sent) {
  if (sent.empty()) {
    return "sigmactl sent no token: set SIGMAD_TOKEN to the daemon's token "
           "(or SIGMAD_TOKEN_FILE to a file holding it)";
  }
  const char* env = std::getenv("SIGMAD_TOKEN");
  const bool from_env = env != nullptr && *env != '\0';
  return std::string("the token sigmactl sent, from ") +
         (from_env ? "SIGMAD_TOKEN" : "the file SIGMAD_TOKEN_FILE names") +
         ", is not the daemon's";
}

}  // namespace

nlohmann::json SayHello(client::Client& c) {
  const std::string token = TokenFromEnvironment();
  try {
    return c.Hello(token, "sigmactl");
  } catch (const client::ClientError& e) {
    if (e.code() != static_cast<int>(RpcErrorCode::kUnauthorized)) throw;
    throw client::ClientError(e.code(), e.message() + "; " + TokenHint(token),
                              e.data());
  }
}

client::Client Connect(const std::string& address,
                       const ConnectionFlags& flags) {
  const auto timeout =
      std::chrono::milliseconds(static_cast<long long>(flags.timeout_s * 1e3));
  return client::Client::Connect(address, timeout, ResolveTls(flags.tls));
}

client::Client OpenClient(const ConnectionFlags& flags, nlohmann::json* hello) {
  const std::string address = ResolveAddress(flags.addr);
  if (address.find(',') != std::string::npos) {
    throw InvalidArgumentError(
        "this command talks to one daemon: give one address, not the list '" +
        address + "'");
  }
  client::Client c = Connect(address, flags);
  nlohmann::json result = SayHello(c);
  if (hello != nullptr) *hello = std::move(result);
  return c;
}

void PrintJson(const nlohmann::json& j) {
  std::cout << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)
            << "\n";
}

std::string Human(const nlohmann::json& j) {
  if (j.is_string()) return j.get<std::string>();
  if (j.is_number_float()) {
    std::ostringstream out;
    out << std::setprecision(4) << j.get<double>();
    return out.str();
  }
  if (j.is_array()) {
    std::string out = "(";
    for (std::size_t i = 0; i < j.size(); ++i) {
      if (i > 0) out += ' ';
      out += Human(j[i]);
    }
    return out + ")";
  }
  if (j.is_null()) return "-";
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace sigmad::cli
