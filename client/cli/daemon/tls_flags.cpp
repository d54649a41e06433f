#include "cli/daemon/tls_flags.h"

#include <cstdlib>

#include "sigmad/error.h"

namespace sigmad::cli {
namespace {

std::string FromEnvironment(const std::string& flag, const char* variable) {
  if (!flag.empty()) return flag;
  const char* env = std::getenv(variable);
  return env != nullptr ? env : "";
}

// SIGMAD_TLS=1 (or true, yes, on) turns TLS on.
bool TlsFromEnvironment() {
  const char* env = std::getenv("SIGMAD_TLS");
  if (env == nullptr) return false;
  const std::string value = env;
  return value == "1" || value == "true" || value == "yes" || value == "on";
}

}  // namespace

void AddTlsFlags(CLI::App* cmd, TlsFlags& flags) {
  cmd->add_flag("--tls", flags.tls,
                "Connect with TLS, the server's certificate checked against "
                "the system's CAs or --tls-ca and its name against --addr's "
                "host (default: SIGMAD_TLS=1)");
  cmd->add_option("--tls-ca", flags.ca_file,
                  "With --tls: PEM CA certificates to check the server's "
                  "against (default: SIGMAD_TLS_CA, else the system's)");
  cmd->add_option("--tls-cert", flags.cert_file,
                  "With --tls: PEM client certificate, for a daemon that "
                  "requires one (default: SIGMAD_TLS_CERT)");
  cmd->add_option("--tls-key", flags.key_file,
                  "With --tls: the client certificate's PEM private key "
                  "(default: SIGMAD_TLS_KEY)");
}

client::TlsOptions ResolveTls(const TlsFlags& flags) {
  client::TlsOptions tls;
  if (flags.off) return tls;
  tls.enabled = flags.tls || TlsFromEnvironment();
  if (!tls.enabled) {
    if (!flags.ca_file.empty() || !flags.cert_file.empty() ||
        !flags.key_file.empty()) {
      throw InvalidArgumentError(
          "--tls-ca, --tls-cert and --tls-key need --tls (or SIGMAD_TLS=1)");
    }
    return tls;
  }
  tls.ca_file = FromEnvironment(flags.ca_file, "SIGMAD_TLS_CA");
  tls.cert_file = FromEnvironment(flags.cert_file, "SIGMAD_TLS_CERT");
  tls.key_file = FromEnvironment(flags.key_file, "SIGMAD_TLS_KEY");
  if (const std::string problem = tls.Validate(); !problem.empty()) {
    throw InvalidArgumentError(problem);
  }
  return tls;
}

}  // namespace sigmad::cli
