#include "server_tls.h"

#include <openssl/err.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "sigmad/error.h"

namespace sigmad::server {
namespace {

// A file named by a flag must be there and readable; else the daemon says
// which and why before it tries to parse it.
void CheckReadable(const char* flag, const std::string& file) {
  std::ifstream in(file);
  if (!in) {
    throw IoError(std::string("cannot read ") + flag + " " + file + ": " +
                  std::strerror(errno));
  }
}

// The OpenSSL reason in a loader's error code.
std::string Reason(const boost::system::error_code& error) {
  return error.message();
}

// The key is a key, but not the certificate's.
bool KeyMismatch(const boost::system::error_code& error) {
  const auto code = static_cast<unsigned long>(error.value());
  return error.category() == asio::error::get_ssl_category() &&
         ERR_GET_LIB(code) == ERR_LIB_X509 &&
         ERR_GET_REASON(code) == X509_R_KEY_VALUES_MISMATCH;
}

}  // namespace

ServerTls::ServerTls() : context_(asio::ssl::context::tls_server) {}

std::shared_ptr<ServerTls> ServerTls::Load(const TlsFiles& files) {
  CheckReadable("--tls-cert", files.cert_file);
  CheckReadable("--tls-key", files.key_file);
  if (!files.client_ca_file.empty()) {
    CheckReadable("--tls-ca", files.client_ca_file);
  }
  std::shared_ptr<ServerTls> tls(new ServerTls());
  asio::ssl::context& context = tls->context_;
  context.set_options(
      asio::ssl::context::default_workarounds | asio::ssl::context::no_sslv2 |
      asio::ssl::context::no_sslv3 | asio::ssl::context::no_tlsv1 |
      asio::ssl::context::no_tlsv1_1 | asio::ssl::context::no_compression |
      asio::ssl::context::single_dh_use);
  SSL_CTX* native = context.native_handle();
  SSL_CTX_set_min_proto_version(native, TLS1_2_VERSION);
  boost::system::error_code error;
  context.use_certificate_chain_file(files.cert_file, error);
  if (error) {
    throw IoError("--tls-cert " + files.cert_file +
                  " holds no usable PEM certificate: " + Reason(error));
  }
  context.use_private_key_file(files.key_file, asio::ssl::context::pem, error);
  if (error && !KeyMismatch(error)) {
    throw IoError("--tls-key " + files.key_file +
                  " holds no usable PEM private key: " + Reason(error));
  }
  if (error || SSL_CTX_check_private_key(native) != 1) {
    ERR_clear_error();
    throw IoError("--tls-key " + files.key_file +
                  " is not the key of the certificate in --tls-cert " +
                  files.cert_file);
  }
  if (!files.client_ca_file.empty()) {
    context.load_verify_file(files.client_ca_file, error);
    if (error) {
      throw IoError("--tls-ca " + files.client_ca_file +
                    " holds no usable PEM CA certificate: " + Reason(error));
    }
    // The CAs a client is told to present a certificate of.
    SSL_CTX_set_client_CA_list(
        native, SSL_load_client_CA_file(files.client_ca_file.c_str()));
    context.set_verify_mode(asio::ssl::verify_peer |
                            asio::ssl::verify_fail_if_no_peer_cert);
    // A resumed session must carry the same context for the client's
    // certificate to count.
    static constexpr unsigned char kSessionContext[] = "sigmad";
    SSL_CTX_set_session_id_context(native, kSessionContext,
                                   sizeof kSessionContext - 1);
    tls->verifies_clients_ = true;
  }
  return tls;
}

std::string TlsFailure(const boost::system::error_code& error, SSL* ssl) {
  if (error == asio::error::eof ||
      error == asio::ssl::error::stream_truncated) {
    return "the peer closed the connection before the TLS handshake ended";
  }
  if (error.category() != asio::error::get_ssl_category()) {
    return error.message();
  }
  const int reason = ERR_GET_REASON(static_cast<unsigned long>(error.value()));
  std::string text = error.message();
  if (reason == SSL_R_WRONG_VERSION_NUMBER || reason == SSL_R_HTTP_REQUEST ||
      reason == SSL_R_PACKET_LENGTH_TOO_LONG ||
      reason == SSL_R_UNKNOWN_PROTOCOL) {
    text += " (not a TLS client: this daemon takes TLS only)";
  } else if (reason == SSL_R_CERTIFICATE_VERIFY_FAILED && ssl != nullptr) {
    text += std::string(": ") +
            X509_verify_cert_error_string(SSL_get_verify_result(ssl));
  }
  return text;
}

}  // namespace sigmad::server
