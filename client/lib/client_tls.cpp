#include "lib/client_tls.h"

#include <openssl/err.h>
#include <openssl/ssl.h>
#include <openssl/x509v3.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "sigmad/error.h"

namespace sigmad::client {
namespace {

namespace ssl = boost::asio::ssl;

void CheckReadable(const char* what, const std::string& file) {
  std::ifstream in(file);
  if (!in) {
    throw IoError(std::string("cannot read the ") + what + " " + file + ": " +
                  std::strerror(errno));
  }
}

// OpenSSL's reason alone ("certificate verify failed"), else the message.
std::string Reason(const boost::system::error_code& error) {
  if (error.category() == boost::asio::error::get_ssl_category()) {
    const char* reason =
        ERR_reason_error_string(static_cast<unsigned long>(error.value()));
    if (reason != nullptr) return reason;
  }
  return error.message();
}

int ReasonCode(const boost::system::error_code& error) {
  if (error.category() != boost::asio::error::get_ssl_category()) return 0;
  return ERR_GET_REASON(static_cast<unsigned long>(error.value()));
}

void LoadClientCertificate(ssl::context& context, const TlsOptions& o) {
  CheckReadable("TLS client certificate", o.cert_file);
  CheckReadable("TLS client key", o.key_file);
  boost::system::error_code error;
  context.use_certificate_chain_file(o.cert_file, error);
  if (error) {
    throw IoError("the TLS client certificate " + o.cert_file +
                  " holds no usable PEM certificate: " + Reason(error));
  }
  context.use_private_key_file(o.key_file, ssl::context::pem, error);
  const bool mismatch =
      error &&
      ERR_GET_LIB(static_cast<unsigned long>(error.value())) == ERR_LIB_X509 &&
      ReasonCode(error) == X509_R_KEY_VALUES_MISMATCH;
  if (error && !mismatch) {
    throw IoError("the TLS client key " + o.key_file +
                  " holds no usable PEM private key: " + Reason(error));
  }
  if (error || SSL_CTX_check_private_key(context.native_handle()) != 1) {
    ERR_clear_error();
    throw IoError("the TLS client key " + o.key_file +
                  " is not the key of the certificate " + o.cert_file);
  }
}

}  // namespace

ssl::context MakeClientTlsContext(const TlsOptions& options) {
  if (const std::string problem = options.Validate(); !problem.empty()) {
    throw InvalidArgumentError(problem);
  }
  ssl::context context(ssl::context::tls_client);
  context.set_options(ssl::context::default_workarounds |
                      ssl::context::no_sslv2 | ssl::context::no_sslv3 |
                      ssl::context::no_tlsv1 | ssl::context::no_tlsv1_1 |
                      ssl::context::no_compression);
  SSL_CTX_set_min_proto_version(context.native_handle(), TLS1_2_VERSION);
  context.set_verify_mode(ssl::verify_peer);
  boost::system::error_code error;
  if (options.ca_file.empty()) {
    context.set_default_verify_paths(error);
    if (error) {
      throw IoError("cannot load the system's CA certificates: " +
                    Reason(error));
    }
  } else {
    CheckReadable("TLS CA file", options.ca_file);
    context.load_verify_file(options.ca_file, error);
    if (error) {
      throw IoError("the TLS CA file " + options.ca_file +
                    " holds no usable PEM certificate: " + Reason(error));
    }
  }
  if (!options.cert_file.empty()) LoadClientCertificate(context, options);
  return context;
}

void PrepareTlsSession(SSL* session, const std::string& host) {
  boost::system::error_code not_ip;
  boost::asio::ip::make_address(host, not_ip);
  if (!not_ip) {
    X509_VERIFY_PARAM_set1_ip_asc(SSL_get0_param(session), host.c_str());
    return;
  }
  SSL_set_tlsext_host_name(session, host.c_str());
  SSL_set1_host(session, host.c_str());
}

std::string TlsHandshakeFailure(const boost::system::error_code& error,
                                SSL* session) {
  if (error == boost::asio::error::eof ||
      error == ssl::error::stream_truncated ||
      error == boost::asio::error::connection_reset) {
    return "the server closed the connection during the handshake";
  }
  const long verify = SSL_get_verify_result(session);
  if (ReasonCode(error) == SSL_R_CERTIFICATE_VERIFY_FAILED &&
      verify != X509_V_OK) {
    return std::string("certificate verify failed: ") +
           X509_verify_cert_error_string(verify);
  }
  std::string reason = Reason(error);
  if (ReasonCode(error) == SSL_R_WRONG_VERSION_NUMBER) {
    reason +=
        " (the server does not answer in TLS: was it started with "
        "--tls-cert?)";
  }
  return reason;
}

std::string TlsSessionFailure(const boost::system::error_code& error) {
  if (error.category() != boost::asio::error::get_ssl_category() ||
      error == ssl::error::stream_truncated) {
    return "";
  }
  std::string reason = Reason(error);
  switch (ReasonCode(error)) {
    case SSL_R_TLSV13_ALERT_CERTIFICATE_REQUIRED:
      reason +=
          " (the server requires a client certificate: give --tls-cert "
          "and --tls-key)";
      break;
    case SSL_R_TLSV1_ALERT_UNKNOWN_CA:
    case SSL_R_SSLV3_ALERT_BAD_CERTIFICATE:
    case SSL_R_SSLV3_ALERT_CERTIFICATE_EXPIRED:
      reason += " (the server does not accept the client certificate)";
      break;
    default:
      break;
  }
  return "the server ended the TLS session: " + reason;
}

}  // namespace sigmad::client
