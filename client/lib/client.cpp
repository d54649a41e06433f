// The only translation unit of the client that includes Asio.
#include "lib/client.h"

#include <array>
#include <charconv>
#include <deque>
#include <unordered_map>
#include <unordered_set>

#include "lib/address.h"
#include "lib/asio.h"
#include "lib/reply_scan.h"
#include "sigmad/error.h"

namespace sigmad::client {
namespace {

namespace asio = boost::asio;
using boost::asio::ip::tcp;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

// A line longer than this is not a frame the protocol allows.
constexpr std::size_t kMaxFrameBytes = 64u << 20;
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
  bool open = false;
  std::string input;  // bytes read, not yet a whole line
  std::array<char, 64 * 1024> chunk{};
  std::uint64_t next_id = 1;
  std::unordered_set<std::uint64_t> pending;
  std::unordered_map<std::uint64_t, Response> ready;
  std::deque<std::uint64_t> ready_order;
  NotificationHandler handler;
  std::optional<std::pair<std::string, std::string>> hello;
  bool skip_results = false;
  // The request being written, reused so that sending allocates nothing
  // once it has grown; and the last method, with its quotes and escapes.
  std::string outgoing;
  std::string method;
  std::string quoted_method;

  Impl(std::string text, std::chrono::milliseconds t)
      : address_text(std::move(text)),
        address(ParseAddress(address_text)),
        timeout(t) {}

  // Runs the io_context until the operation that sets `done` completes or
  // `deadline` passes; then cancels it. True if it completed in time.
  bool Run(Clock::time_point deadline, const bool& done) {
    io.restart();
    io.run_until(deadline);
    if (done) return true;
    boost::system::error_code ignored;
    socket.cancel(ignored);
    io.restart();
    io.run();
    return false;
  }

  [[noreturn]] void Fail(const std::string& what) {
    Close();
    throw ClientError::Transport(address_text + ": " + what);
  }

  void Close() {
    boost::system::error_code ignored;
    socket.close(ignored);
    open = false;
    input.clear();
    pending.clear();
  }

  void Open() {
    Close();
    const Clock::time_point deadline = Clock::now() + timeout;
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
    if (error)
      Fail("cannot resolve '" + address.host + "': " + error.message());
    done = false;
    asio::async_connect(
        socket, endpoints,
        [&](const boost::system::error_code& ec, const tcp::endpoint&) {
          done = true;
          error = ec;
        });
    if (!Run(deadline, done)) {
      Fail("cannot connect within " + Seconds(timeout) +
           " (is sigmad running?)");
    }
    if (error) {
      Fail("cannot connect: " + error.message() + " (is sigmad running?)");
    }
    socket.set_option(tcp::no_delay(true), error);
    // Synchronous writes return rather than block (see Write).
    socket.non_blocking(true, error);
    open = true;
  }

  void Write(const std::string& frame) {
    if (!open) Fail("not connected (call Reconnect)");
    // A frame usually fits in the socket's buffer: one send, without a
    // round of the io_context (which would poll the reactor as well).
    boost::system::error_code error;
    std::size_t written = socket.write_some(asio::buffer(frame), error);
    if (error == asio::error::would_block) {
      written = 0;
    } else if (error) {
      Fail("write failed: " + error.message());
    }
    if (written == frame.size()) return;
    // The rest waits for room, up to the deadline.
    bool done = false;
    error.clear();
    asio::async_write(socket, asio::buffer(frame) + written,
                      [&](const boost::system::error_code& ec, std::size_t) {
                        done = true;
                        error = ec;
                      });
    if (!Run(Clock::now() + timeout, done)) {
      Fail("timed out after " + Seconds(timeout) + " writing a request");
    }
    if (error) Fail("write failed: " + error.message());
  }

  // Reads what arrives before `deadline` and handles the whole lines.
  // False if nothing arrived in time. Notifications handled are added to
  // *notifications.
  bool ReadSome(Clock::time_point deadline, int* notifications) {
    if (!open) Fail("not connected (call Reconnect)");
    bool done = false;
    boost::system::error_code error;
    std::size_t n = 0;
    socket.async_read_some(
        asio::buffer(chunk),
        [&](const boost::system::error_code& ec, std::size_t bytes) {
          done = true;
          error = ec;
          n = bytes;
        });
    const bool in_time = Run(deadline, done);
    if (n > 0) input.append(chunk.data(), n);
    if (!in_time || (error == asio::error::operation_aborted)) {
      if (n == 0) return false;
    } else if (error == asio::error::eof) {
      Fail("the server closed the connection");
    } else if (error) {
      Fail("read failed: " + error.message());
    }
    HandleLines(notifications);
    return true;
  }

  void HandleLines(int* notifications) {
    std::size_t begin = 0;
    for (;;) {
      const std::size_t end = input.find('\n', begin);
      if (end == std::string::npos) break;
      const std::string_view line(input.data() + begin, end - begin);
      begin = end + 1;
      if (line.find_first_not_of(" \t\r") == std::string_view::npos) continue;
      if (skip_results && KeepWithoutResult(line)) continue;
      json message = json::parse(line, nullptr, false);
      if (message.is_discarded()) {
        Fail("the server sent a line that is not JSON");
      }
      if (message.is_array()) {
        for (json& m : message) HandleMessage(m, notifications);
      } else {
        HandleMessage(message, notifications);
      }
    }
    input.erase(0, begin);
    if (input.size() > kMaxFrameBytes) {
      Fail("the server sent a line over " +
           std::to_string(kMaxFrameBytes >> 20) + " MiB");
    }
  }

  static ClientError ErrorOf(const json& e) {
    const int code = e.contains("code") && e["code"].is_number_integer()
                         ? e["code"].get<int>()
                         : -32603;
    std::string message = e.contains("message") && e["message"].is_string()
                              ? e["message"].get<std::string>()
                              : std::string("error without a message");
    return ClientError(code, message, e.contains("data") ? e["data"] : json());
  }

  void HandleMessage(json& m, int* notifications) {
    if (!m.is_object()) Fail("the server sent a message that is not an object");
    const auto id = m.find("id");
    const bool has_id = id != m.end() && !id->is_null();
    if (m.contains("method") && !has_id) {
      ++*notifications;
      if (handler) {
        handler(m["method"].is_string() ? m["method"].get<std::string>() : "",
                m.contains("params") ? m["params"] : json::object());
      }
      return;
    }
    if (!has_id) {
      // An error about no request in particular (a frame it could not
      // parse, a limit): the server closes the connection after it.
      const ClientError error =
          m.contains("error")
              ? ErrorOf(m["error"])
              : ClientError::Transport("the server sent a response without id");
      Close();
      throw error;
    }
    if (!id->is_number_unsigned()) return;  // not ours
    Response response;
    response.id = id->get<std::uint64_t>();
    if (!pending.contains(response.id)) return;
    if (m.contains("error")) {
      response.error = ErrorOf(m["error"]);
    } else {
      response.result = std::move(m["result"]);
    }
    Keep(std::move(response));
  }

  // With skip_results: takes a line that is plainly a result of ours (or of
  // no request of ours) from its id alone. False when it needs the parser.
  bool KeepWithoutResult(std::string_view line) {
    const std::optional<ReplyShape> shape = ScanReply(line);
    if (!shape || !shape->id || !shape->has_result || shape->has_error ||
        shape->has_method) {
      return false;
    }
    Response response;
    response.id = *shape->id;
    if (pending.contains(response.id)) Keep(std::move(response));
    return true;
  }

  // A response to request `r.id`, in flight until now.
  void Keep(Response r) {
    const std::uint64_t key = r.id;
    pending.erase(key);
    ready.emplace(key, std::move(r));
    ready_order.push_back(key);
  }

  // {"jsonrpc":"2.0","id":id,"method":method,"params":params_json}\n into
  // `outgoing`.
  void BuildFrame(std::uint64_t id, const std::string& method_name,
                  std::string_view params_json) {
    if (method_name != method || quoted_method.empty()) {
      method = method_name;
      quoted_method = json(method_name).dump();
    }
    std::array<char, 24> digits{};
    char* end =
        std::to_chars(digits.data(), digits.data() + digits.size(), id).ptr;
    outgoing.clear();
    outgoing.append(R"({"jsonrpc":"2.0","id":)");
    outgoing.append(digits.data(), end);
    outgoing.append(R"(,"method":)");
    outgoing.append(quoted_method);
    outgoing.append(R"(,"params":)");
    outgoing.append(params_json);
    outgoing.append("}\n");
  }

  std::optional<Response> TakeAny() {
    while (!ready_order.empty()) {
      const std::uint64_t key = ready_order.front();
      ready_order.pop_front();
      const auto it = ready.find(key);
      if (it == ready.end()) continue;  // taken by Receive(id)
      Response r = std::move(it->second);
      ready.erase(it);
      return r;
    }
    return std::nullopt;
  }
};

Client::Client(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Client::Client(Client&&) noexcept = default;
Client& Client::operator=(Client&&) noexcept = default;
Client::~Client() = default;

Client Client::Connect(const std::string& address,
                       std::chrono::milliseconds timeout) {
  auto impl = std::make_unique<Impl>(address, timeout);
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
  impl_->BuildFrame(id, method, params_json);
  impl_->Write(impl_->outgoing);
  impl_->pending.insert(id);
  return id;
}

nlohmann::json Client::Receive(std::uint64_t id) {
  const Clock::time_point deadline = Clock::now() + impl_->timeout;
  int notifications = 0;
  for (;;) {
    const auto it = impl_->ready.find(id);
    if (it != impl_->ready.end()) {
      Response r = std::move(it->second);
      impl_->ready.erase(it);
      if (r.error) throw *r.error;
      return std::move(r.result);
    }
    if (!impl_->pending.contains(id)) {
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
    if (std::optional<Response> r = impl_->TakeAny()) return r;
    if (impl_->pending.empty()) {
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
  impl_->handler = std::move(handler);
}

void Client::set_skip_results(bool skip) { impl_->skip_results = skip; }

void Client::Reconnect() {
  impl_->ready.clear();
  impl_->ready_order.clear();
  impl_->Open();
  if (impl_->hello) {
    const auto [token, name] = *impl_->hello;
    Hello(token, name);
  }
}

std::size_t Client::in_flight() const { return impl_->pending.size(); }
std::chrono::milliseconds Client::timeout() const { return impl_->timeout; }
void Client::set_timeout(std::chrono::milliseconds timeout) {
  impl_->timeout = timeout;
}
const std::string& Client::address() const { return impl_->address_text; }

}  // namespace sigmad::client
