// The only translation unit of the client that includes Asio.
#include "lib/client.h"

#include <array>
#include <optional>
#include <utility>

#include "lib/address.h"
#include "lib/asio.h"
#include "lib/client_tls.h"
#include "lib/request_frame.h"
#include "lib/request_table.h"
#include "lib/response_reader.h"
#include "sigmad/error.h"

namespace sigmad::client {
namespace {

namespace asio = boost::asio;
using boost::asio::ip::tcp;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

constexpr int kProtocolVersion = 1;

std::string Seconds(std::chrono::milliseconds d) {
  const double s = static_cast<double>(d.count()) / 1e3;
  std::string text = std::to_string(s);
  text.erase(text.find_last_not_of('0') + 1);
  if (!text.empty() && text.back() == '.') text.pop_back();
  return text + " s";
}

}  // namespace

ClientError::ClientError(int code, const std::string& message,
                         nlohmann::json data)
    : std::runtime_error(code == kTransport ? message
                                            : message + " (error " +
                                                  std::to_string(code) + ")"),
      code_(code),
      message_(message),
      data_(std::move(data)) {}

struct Client::Impl {
  std::string address_text;
  Address address;
  std::chrono::milliseconds timeout;
  asio::io_context io;
  tcp::socket socket{io};
  std::optional<asio::ssl::context> tls_context;  // TLS on
  // This connection's TLS session over `socket`.
  std::optional<asio::ssl::stream<tcp::socket&>> tls;
  bool open = false;
  bool answered = false;  // a byte arrived on this connection
  std::array<char, 64 * 1024> chunk{};
  std::uint64_t next_id = 1;
  RequestTable requests;
  ResponseReader reader;
  RequestFrame frame;
  std::optional<std::pair<std::string, std::string>> hello;

  Impl(std::string text, std::chrono::milliseconds t,
       const TlsOptions& tls_options)
      : address_text(std::move(text)),
        address(ParseAddress(address_text)),
        timeout(t) {
    if (tls_options.enabled) tls_context = MakeClientTlsContext(tls_options);
  }

  // Runs the io_context until the operation that sets `done` completes or
  // `deadline` passes; then cancels it. True if it completed in time.
  bool Run(Clock::time_point deadline, const bool& done);
  // Closes the connection and throws ClientError (transport) saying `what`.
  [[noreturn]] void Fail(const std::string& what);
  // Closes the connection; the requests in flight are lost.
  void Close();
  // (Re)opens the connection: resolves the address and connects to it
  // within the timeout.
  void Open();
  tcp::resolver::results_type Resolve(Clock::time_point deadline);
  void Connect(const tcp::resolver::results_type& endpoints,
               Clock::time_point deadline);
  // The TLS session over the connected socket, by `deadline`.
  void Handshake(Clock::time_point deadline);
  // Closes the connection and throws what a failed read or write says.
  [[noreturn]] void FailIo(const char* what,
                           const boost::system::error_code& error);
  // Writes the whole of `frame`, within the timeout.
  void Write(const std::string& frame);
  // Reads what arrives before `deadline` and handles the whole lines.
  // False if nothing arrived in time. Notifications handled are added to
  // *notifications.
  bool ReadSome(Clock::time_point deadline, int* notifications);
};

bool Client::Impl::Run(Clock::time_point deadline, const bool& done) {
  io.restart();
  io.run_until(deadline);
  if (done) return true;
  boost::system::error_code ignored;
  socket.cancel(ignored);
  io.restart();
  io.run();
  return false;
}

void Client::Impl::Fail(const std::string& what) {
  Close();
  throw ClientError::Transport(address_text + ": " + what);
}

void Client::Impl::Close() {
  boost::system::error_code ignored;
  tls.reset();
  socket.close(ignored);
  open = false;
  answered = false;
  reader.Clear();
  requests.ForgetInFlight();
}

void Client::Impl::Open() {
  Close();
  const Clock::time_point deadline = Clock::now() + timeout;
  Connect(Resolve(deadline), deadline);
  boost::system::error_code error;
  socket.set_option(tcp::no_delay(true), error);
  // Synchronous writes return rather than block (see Write).
  socket.non_blocking(true, error);
  if (tls_context) Handshake(deadline);
  open = true;
}

void Client::Impl::Handshake(Clock::time_point deadline) {
  tls.emplace(socket, *tls_context);
  PrepareTlsSession(tls->native_handle(), address.host);
  bool done = false;
  boost::system::error_code error;
  tls->async_handshake(asio::ssl::stream_base::client,
                       [&](const boost::system::error_code& ec) {
                         done = true;
                         error = ec;
                       });
  const bool in_time = Run(deadline, done);
  const std::string failure =
      !in_time ? "no answer within " + Seconds(timeout)
      : error  ? TlsHandshakeFailure(error, tls->native_handle())
               : std::string();
  if (failure.empty()) return;
  Close();
  throw ClientError::Transport("TLS handshake with " + address_text +
                               " failed: " + failure);
}

void Client::Impl::FailIo(const char* what,
                          const boost::system::error_code& error) {
  if (error == asio::error::eof ||
      error == asio::ssl::error::stream_truncated) {
    if (!answered && !tls) {
      Fail(
          "the server closed the connection without a reply (a daemon "
          "with TLS closes plain connections: connect with TLS, sigmactl "
          "--tls)");
    }
    Fail("the server closed the connection");
  }
  if (tls) {
    const std::string session = TlsSessionFailure(error);
    if (!session.empty()) Fail(session);
  }
  Fail(std::string(what) + " failed: " + error.message());
}

tcp::resolver::results_type Client::Impl::Resolve(Clock::time_point deadline) {
  tcp::resolver resolver(io);
  bool done = false;
  boost::system::error_code error;
  tcp::resolver::results_type endpoints;
  resolver.async_resolve(address.host, std::to_string(address.port),
                         [&](const boost::system::error_code& ec,
                             tcp::resolver::results_type results) {
                           done = true;
                           error = ec;
                           endpoints = std::move(results);
                         });
  io.restart();
  io.run_until(deadline);
  if (!done) {
    resolver.cancel();
    io.restart();
    io.run();
    Fail("cannot resolve '" + address.host + "' within " + Seconds(timeout));
  }
  if (error) Fail("cannot resolve '" + address.host + "': " + error.message());
  return endpoints;
}

void Client::Impl::Connect(const tcp::resolver::results_type& endpoints,
                           Clock::time_point deadline) {
  bool done = false;
  boost::system::error_code error;
  asio::async_connect(
      socket, endpoints,
      [&](const boost::system::error_code& ec, const tcp::endpoint&) {
        done = true;
        error = ec;
      });
  if (!Run(deadline, done)) {
    Fail("cannot connect within " + Seconds(timeout) + " (is sigmad running?)");
  }
  if (error) {
    Fail("cannot connect: " + error.message() + " (is sigmad running?)");
  }
}

void Client::Impl::Write(const std::string& frame) {
  if (!open) Fail("not connected (call Reconnect)");
  // A frame usually fits in the socket's buffer: one send, without a
  // round of the io_context (which would poll the reactor as well). A TLS
  // record is written by the session's own asynchronous write.
  boost::system::error_code error;
  std::size_t written = 0;
  if (!tls) written = socket.write_some(asio::buffer(frame), error);
  if (error == asio::error::would_block) {
    written = 0;
  } else if (error) {
    FailIo("write", error);
  }
  if (written == frame.size()) return;
  // The rest waits for room, up to the deadline.
  bool done = false;
  error.clear();
  const auto on_written = [&](const boost::system::error_code& ec,
                              std::size_t) {
    done = true;
    error = ec;
  };
  if (tls) {
    asio::async_write(*tls, asio::buffer(frame), on_written);
  } else {
    asio::async_write(socket, asio::buffer(frame) + written, on_written);
  }
  if (!Run(Clock::now() + timeout, done)) {
    Fail("timed out after " + Seconds(timeout) + " writing a request");
  }
  if (error) FailIo("write", error);
}

bool Client::Impl::ReadSome(Clock::time_point deadline, int* notifications) {
  if (!open) Fail("not connected (call Reconnect)");
  bool done = false;
  boost::system::error_code error;
  std::size_t n = 0;
  const auto on_read = [&](const boost::system::error_code& ec,
                           std::size_t bytes) {
    done = true;
    error = ec;
    n = bytes;
  };
  if (tls) {
    tls->async_read_some(asio::buffer(chunk), on_read);
  } else {
    socket.async_read_some(asio::buffer(chunk), on_read);
  }
  const bool in_time = Run(deadline, done);
  if (n > 0) {
    reader.Append(chunk.data(), n);
    answered = true;
  }
  if (!in_time || (error == asio::error::operation_aborted)) {
    if (n == 0) return false;
  } else if (error) {
    FailIo("read", error);
  }
  if (std::optional<ReadStop> stop =
          reader.HandleLines(requests, notifications)) {
    if (!stop->error) Fail(stop->violation);
    Close();
    throw *stop->error;
  }
  return true;
}

Client::Client(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Client::Client(Client&&) noexcept = default;
Client& Client::operator=(Client&&) noexcept = default;
Client::~Client() = default;

Client Client::Connect(const std::string& address,
                       std::chrono::milliseconds timeout,
                       const TlsOptions& tls) {
  auto impl = std::make_unique<Impl>(address, timeout, tls);
  impl->Open();
  return Client(std::move(impl));
}

nlohmann::json Client::Hello(const std::string& token,
                             const std::string& client_name) {
  json params = {{"protocol", kProtocolVersion}};
  if (!token.empty()) params["token"] = token;
  if (!client_name.empty()) params["client"] = client_name;
  json result = Call("hello", std::move(params));
  impl_->hello = std::make_pair(token, client_name);
  return result;
}

nlohmann::json Client::Call(const std::string& method, nlohmann::json params) {
  return Receive(Send(method, std::move(params)));
}

std::uint64_t Client::Send(const std::string& method, nlohmann::json params) {
  return SendSerialized(method, params.is_null() ? "{}" : params.dump());
}

std::uint64_t Client::SendSerialized(const std::string& method,
                                     std::string_view params_json) {
  const std::uint64_t id = impl_->next_id++;
  impl_->Write(impl_->frame.Build(id, method, params_json));
  impl_->requests.Sent(id);
  return id;
}

nlohmann::json Client::Receive(std::uint64_t id) {
  const Clock::time_point deadline = Clock::now() + impl_->timeout;
  int notifications = 0;
  for (;;) {
    if (std::optional<Response> r = impl_->requests.Take(id)) {
      if (r->error) throw *r->error;
      return std::move(r->result);
    }
    if (!impl_->requests.InFlight(id)) {
      throw InvalidArgumentError("no request " + std::to_string(id) +
                                 " in flight");
    }
    if (!impl_->ReadSome(deadline, &notifications)) {
      impl_->Fail("no response within " + Seconds(impl_->timeout));
    }
  }
}

Response Client::ReceiveAny() {
  const Clock::time_point deadline = Clock::now() + impl_->timeout;
  std::optional<Response> r = ReceiveAnyUntil(deadline);
  if (!r) impl_->Fail("no response within " + Seconds(impl_->timeout));
  return std::move(*r);
}

std::optional<Response> Client::ReceiveAnyUntil(
    std::chrono::steady_clock::time_point deadline) {
  int notifications = 0;
  for (;;) {
    if (std::optional<Response> r = impl_->requests.TakeAny()) return r;
    if (impl_->requests.in_flight() == 0) {
      throw InvalidArgumentError("no request in flight");
    }
    if (!impl_->ReadSome(deadline, &notifications)) return std::nullopt;
  }
}

int Client::Poll(std::chrono::milliseconds wait) {
  int notifications = 0;
  impl_->ReadSome(Clock::now() + wait, &notifications);
  return notifications;
}

void Client::OnNotification(NotificationHandler handler) {
  impl_->reader.OnNotification(std::move(handler));
}

void Client::set_skip_results(bool skip) {
  impl_->reader.set_skip_results(skip);
}

void Client::Reconnect() {
  impl_->requests.ForgetArrived();
  impl_->Open();
  if (impl_->hello) {
    const auto [token, name] = *impl_->hello;
    Hello(token, name);
  }
}

std::size_t Client::in_flight() const { return impl_->requests.in_flight(); }
std::chrono::milliseconds Client::timeout() const { return impl_->timeout; }
void Client::set_timeout(std::chrono::milliseconds timeout) {
  impl_->timeout = timeout;
}
const std::string& Client::address() const { return impl_->address_text; }

}  // namespace sigmad::client
