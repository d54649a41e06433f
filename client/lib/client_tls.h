// The client's side of TLS (tls_options.h): the context made from the
// options, the name checks on one session, and what to say when the
// handshake or the session fails. Used by client.cpp only.
#pragma once

#include <string>

#include "lib/asio.h"
#include "lib/tls_options.h"

namespace sigmad::client {

// Throws IoError naming a file that cannot be read or used.
boost::asio::ssl::context MakeClientTlsContext(const TlsOptions& options);

// SNI and the certificate's name (or IP address) checked against `host`.
void PrepareTlsSession(SSL* session, const std::string& host);

// OpenSSL's reason for a failed handshake ("certificate verify failed:
// unable to get local issuer certificate"), with a hint where one helps.
std::string TlsHandshakeFailure(const boost::system::error_code& error,
                                SSL* session);

// The reason for a TLS session that failed after the handshake (the
// server's alert), with a hint; empty if `error` is not a TLS error.
std::string TlsSessionFailure(const boost::system::error_code& error);

}  // namespace sigmad::client
