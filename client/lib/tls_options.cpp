#include "lib/tls_options.h"

namespace sigmad::client {

std::string TlsOptions::Validate() const {
  if (!cert_file.empty() && key_file.empty()) {
    return "--tls-cert needs --tls-key (the certificate's private key)";
  }
  if (cert_file.empty() && !key_file.empty()) {
    return "--tls-key needs --tls-cert (the certificate it is the key of)";
  }
  return "";
}

}  // namespace sigmad::client
