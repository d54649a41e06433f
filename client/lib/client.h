// A blocking JSON-RPC 2.0 client of sigmad (proto-json/PROTOCOL.md):
// newline-delimited JSON over TCP, or TLS over TCP (tls_options.h), one
// connection, used from one thread.
//
//   Client client = Client::Connect("127.0.0.1:7474", 5s);
//   client.Hello(token, "sigmactl");
//   nlohmann::json stats = client.Call("server.stats", {});
//
// Pipelining: Send() returns the request's id at once, Receive(id) waits for
// that response. Responses may arrive in any order; the ones not asked for
// yet are kept until they are. Notifications (job.progress, ...) go to the
// handler set with OnNotification, whenever frames are read.
//
// Every read and write has a deadline (timeout()); a transport failure
// (refused, reset, closed, timed out) throws ClientError with
// is_transport() true, after which the connection is closed and requests in
// flight are lost: Reconnect() opens a new one (and says hello again).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "lib/tls_options.h"

namespace sigmad::client {

// An error response ({code, message, data}) or a transport failure.
class ClientError : public std::runtime_error {
 public:
  // The code of transport failures, outside JSON-RPC's range.
  static constexpr int kTransport = 0;

  ClientError(int code, const std::string& message,
              nlohmann::json data = nullptr);
  static ClientError Transport(const std::string& message) {
    return ClientError(kTransport, message);
  }

  int code() const { return code_; }
  // The server's message (what() adds the code).
  const std::string& message() const { return message_; }
  const nlohmann::json& data() const { return data_; }
  bool is_transport() const { return code_ == kTransport; }

 private:
  int code_;
  std::string message_;
  nlohmann::json data_;
};

// One response: a result, or the error the server sent.
struct Response {
  std::uint64_t id = 0;
  nlohmann::json result;
  std::optional<ClientError> error;
};

class Client {
 public:
  using NotificationHandler = std::function<void(const std::string& method,
                                                 const nlohmann::json& params)>;

  // Connects to "host:port" (ParseAddress) within `timeout`, which is also
  // the deadline of every later read and write; with tls.enabled, the TLS
  // handshake is part of the connect. Throws InvalidArgumentError on a
  // malformed address, IoError on TLS files that cannot be used,
  // ClientError (transport) if it cannot connect ("TLS handshake with
  // HOST:PORT failed: ...").
  static Client Connect(const std::string& address,
                        std::chrono::milliseconds timeout,
                        const TlsOptions& tls = {});

  Client(Client&&) noexcept;
  Client& operator=(Client&&) noexcept;
  ~Client();

  // Sends hello {protocol: 1, token?, client?} and returns its result. An
  // empty token is not sent. Reconnect() repeats it.
  nlohmann::json Hello(const std::string& token,
                       const std::string& client_name);

  // Send + Receive: the result, or throws ClientError.
  nlohmann::json Call(const std::string& method,
                      nlohmann::json params = nlohmann::json::object());

  // Writes one request and returns its id. Null params (`{}` written as an
  // argument makes a null json) are sent as {}: the protocol takes an
  // object, and null there is -32600.
  std::uint64_t Send(const std::string& method,
                     nlohmann::json params = nlohmann::json::object());
  // The same with the params already serialized: `params_json` must be one
  // JSON value (an object, for the protocol's methods). No DOM is built.
  std::uint64_t SendSerialized(const std::string& method,
                               std::string_view params_json);
  // The result of request `id`; throws ClientError on its error response,
  // and (transport) if nothing arrives before the deadline.
  nlohmann::json Receive(std::uint64_t id);
  // The next response of any request, in arrival order (those already
  // received first). Throws ClientError (transport) on failure or deadline.
  Response ReceiveAny();
  // As ReceiveAny, but returns nothing if no response arrives by
  // `deadline` (not an error; the connection stays usable).
  std::optional<Response> ReceiveAnyUntil(
      std::chrono::steady_clock::time_point deadline);
  // Reads frames for up to `wait`, returning as soon as some arrived;
  // notifications go to the handler, responses are kept for Receive.
  // Returns the number of notifications handled.
  int Poll(std::chrono::milliseconds wait);

  void OnNotification(NotificationHandler handler);

  // With `skip` true, a response with a result is read only as far as its
  // id (lib/reply_scan.h): its result stays null (Response::result, and
  // what Receive and Call return), and is not checked beyond its brackets
  // balancing. Error responses, notifications and any line the scan cannot
  // vouch for are parsed in full as always. For load generators, which
  // count answers and do not read them. Off by default.
  void set_skip_results(bool skip);

  // Closes the connection (requests in flight are lost), connects to the
  // same address again and repeats Hello if it was sent before.
  void Reconnect();

  // Requests sent whose responses have not been received.
  std::size_t in_flight() const;
  std::chrono::milliseconds timeout() const;
  void set_timeout(std::chrono::milliseconds timeout);
  const std::string& address() const;

 private:
  struct Impl;
  explicit Client(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace sigmad::client
