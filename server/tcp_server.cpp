#include "tcp_server.h"

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <string_view>
#include <system_error>
#include <thread>
#include <vector>

#include "asio.h"  // first: <utility> before Asio
#include "sigmad/error.h"
#include "sigmad/proto/framing.h"
#include "sigmad/proto/json_limits.h"

namespace sigmad::server {
namespace {

using asio::ip::tcp;
using Strand = asio::strand<asio::io_context::executor_type>;

constexpr std::size_t kReadChunk = 64 * 1024;
// The writer sends every line queued when it looks, in one gathered write
// (one writev for a pipelining peer's replies, not one send each), up to
// this many lines or bytes.
constexpr std::size_t kWriteBatchLines = 64;
constexpr std::size_t kWriteBatchBytes = 256 * 1024;
// What a closing connection reads and drops at most, and for how long after
// its last line.
constexpr std::size_t kMaxDroppedBytes = 4u << 20;
constexpr std::chrono::seconds kLinger(1);
// TCP keepalive: first probe after 60 s of silence, then every 10 s, 5
// unanswered probes drop the connection.
constexpr int kKeepaliveIdleS = 60;
constexpr int kKeepaliveIntervalS = 10;
constexpr int kKeepaliveProbes = 5;

// host:port, host an IPv4/IPv6 literal or "localhost" (brackets allowed).
tcp::endpoint ParseListen(const std::string& listen) {
  const std::size_t colon = listen.rfind(':');
  if (colon == std::string::npos || colon + 1 == listen.size()) {
    throw InvalidArgumentError("--listen: expected host:port, got \"" + listen +
                               "\"");
  }
  std::string host = listen.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  if (host == "localhost") host = "127.0.0.1";
  const std::string port_text = listen.substr(colon + 1);
  int port = 0;
  for (char c : port_text) {
    if (c < '0' || c > '9' || port > 65535) {
      throw InvalidArgumentError("--listen: bad port \"" + port_text + "\"");
    }
    port = port * 10 + (c - '0');
  }
  if (port > 65535) {
    throw InvalidArgumentError("--listen: bad port \"" + port_text + "\"");
  }
  boost::system::error_code ec;
  const asio::ip::address address = asio::ip::make_address(host, ec);
  if (ec) {
    throw InvalidArgumentError("--listen: \"" + host +
                               "\" is not an IP address");
  }
  return tcp::endpoint(address, static_cast<std::uint16_t>(port));
}

// The -32005 replies owed to a frame read while draining: one per request
// with an id (a batch's in one array line), none for notifications; empty
// when none is owed. An unparseable frame gets one with id null.
std::string BusyLine(std::string_view frame, int max_depth) {
  const RpcError busy(
      RpcErrorCode::kBusy,
      "server is shutting down; retry against the restarted daemon");
  nlohmann::json value;
  try {
    value = ParseFrame(frame, max_depth);
  } catch (const std::exception&) {
    return Dispatcher::ErrorLine(busy);
  }
  // As the dispatcher echoes it: a string or a number, else null.
  const auto id_of = [](const nlohmann::json& request) -> nlohmann::json {
    const auto id = request.find("id");
    return id != request.end() && (id->is_string() || id->is_number())
               ? *id
               : nlohmann::json();
  };
  if (value.is_object()) {
    return value.contains("id") ? Dispatcher::ErrorLine(busy, id_of(value))
                                : std::string();
  }
  if (!value.is_array() || value.empty()) return Dispatcher::ErrorLine(busy);
  nlohmann::json replies = nlohmann::json::array();
  for (const nlohmann::json& request : value) {
    if (request.is_object() && !request.contains("id")) continue;
    replies.push_back({{"jsonrpc", "2.0"},
                       {"id", request.is_object() ? id_of(request) : nullptr},
                       {"error", busy.ToJson()}});
  }
  return replies.empty() ? std::string() : DumpLine(replies);
}

// SO_KEEPALIVE with short probes, so that a peer that vanished without a
// FIN (a crashed host, a dropped NAT entry) is noticed in minutes.
void EnableKeepalive(tcp::socket& socket) {
  boost::system::error_code ec;
  socket.set_option(asio::socket_base::keep_alive(true), ec);
  if (ec) {
    spdlog::debug("SO_KEEPALIVE: {}", ec.message());
    return;
  }
  const int fd = socket.native_handle();
  const auto set = [fd](int option, int value, const char* name) {
    if (::setsockopt(fd, IPPROTO_TCP, option, &value, sizeof value) != 0) {
      spdlog::debug("{}: {}", name,
                    std::error_code(errno, std::system_category()).message());
    }
  };
  set(TCP_KEEPIDLE, kKeepaliveIdleS, "TCP_KEEPIDLE");
  set(TCP_KEEPINTVL, kKeepaliveIntervalS, "TCP_KEEPINTVL");
  set(TCP_KEEPCNT, kKeepaliveProbes, "TCP_KEEPCNT");
}

// One connection. Everything but the public entry points runs on strand_.
// The reader dispatches frames; the writer writes queue_; three timers hold
// the deadlines. The reader reads until the end: once the connection is
// closing it drops what the peer still sends, so that the close does not
// reset the connection before the peer has read the last line. The socket
// closes when both coroutines have ended, and every timer is cancelled then
// (each pending wait holds a reference to the connection).
class Connection : public NotificationSink,
                   public std::enable_shared_from_this<Connection> {
 public:
  Connection(tcp::socket socket, Strand strand, std::uint64_t id,
             const TcpServerOptions& options, Dispatcher& dispatcher)
      : strand_(std::move(strand)),
        socket_(std::move(socket)),
        wake_(strand_),
        grace_(strand_),
        hello_timer_(strand_),
        frame_timer_(strand_),
        idle_timer_(strand_),
        framer_(options.max_frame_bytes),
        max_output_bytes_(options.max_output_bytes),
        hello_timeout_(std::max(0, options.hello_timeout_s)),
        frame_timeout_(std::max(0, options.frame_timeout_s)),
        idle_timeout_(std::max(0, options.idle_timeout_s)),
        dispatcher_(dispatcher),
        state_(std::make_shared<ConnectionState>()) {
    state_->id = id;
    boost::system::error_code ec;
    const tcp::endpoint remote = socket_.remote_endpoint(ec);
    state_->peer =
        ec ? "?"
           : remote.address().to_string() + ":" + std::to_string(remote.port());
    wake_.expires_at(Clock::time_point::max());
  }

  const std::shared_ptr<ConnectionState>& state() const { return state_; }

  void Begin(std::function<void()> on_end) {
    on_end_ = std::move(on_end);
    auto self = shared_from_this();
    asio::post(strand_, [self] { self->StartTimers(); });
    asio::co_spawn(strand_, Reader(self), asio::detached);
    asio::co_spawn(strand_, Writer(self), asio::detached);
  }

  // Any thread.
  void SendLine(std::string line) override {
    line.push_back('\n');
    asio::post(strand_,
               [self = shared_from_this(), line = std::move(line)]() mutable {
                 self->Enqueue(std::move(line));
               });
  }

  // Any thread: stop reading, write what is queued, then close.
  void CloseAfterFlush() {
    asio::post(strand_, [self = shared_from_this()] { self->BeginClose(); });
  }

  // Any thread: dispatch no more frames (those read from now on are answered
  // busy); close once the replies still due (at most `grace` more) are
  // written.
  void Drain(std::chrono::milliseconds grace) {
    asio::post(strand_,
               [self = shared_from_this(), grace] { self->StartDrain(grace); });
  }

 private:
  using Clock = std::chrono::steady_clock;

  void Touch() { last_activity_ = Clock::now(); }

  void Enqueue(std::string line) {
    if (closed_) return;
    queued_bytes_ += line.size();
    if (queued_bytes_ > max_output_bytes_) {
      spdlog::warn("peer={} conn={} output queue over {} bytes: disconnecting",
                   state_->peer, state_->id, max_output_bytes_);
      CloseNow();
      return;
    }
    // An unauthorized caller is answered, then disconnected.
    if (line.find("\"code\":-32003") != std::string::npos) closing_ = true;
    queue_.push_back(std::move(line));
    wake_.cancel();
  }

  // The outcome of a frame read: its reply line, or empty when it owes none
  // (a notification). Either way the frame is no longer outstanding, so a
  // notification cannot keep the connection from closing. A reply made on
  // the strand (an update run where it was read) is queued at once, so the
  // replies of one read go out in one write.
  void Reply(std::string line) {
    if (!line.empty()) line.push_back('\n');
    if (strand_.running_in_this_thread()) {
      Answered(std::move(line));
      return;
    }
    asio::post(strand_,
               [self = shared_from_this(), line = std::move(line)]() mutable {
                 self->Answered(std::move(line));
               });
  }

  void Answered(std::string line) {
    if (outstanding_ > 0) --outstanding_;
    if (line.empty()) {
      wake_.cancel();  // the drain may be over
      return;
    }
    Enqueue(std::move(line));
  }

  // The transport's own error (id null), then the close.
  void CloseWithError(const RpcError& error) {
    if (closing_ || closed_) return;
    Enqueue(Dispatcher::ErrorLine(error) + "\n");
    closing_ = true;
    wake_.cancel();
  }

  void StartDrain(std::chrono::milliseconds grace) {
    if (draining_ || closing_) return;
    draining_ = true;
    grace_.expires_after(grace);
    grace_.async_wait(
        [self = shared_from_this()](const boost::system::error_code& error) {
          if (error) return;
          self->closing_ = true;
          self->wake_.cancel();
        });
    wake_.cancel();
  }

  // The writer may stop once the queue is empty.
  bool Done() const {
    if (closing_ || closed_) return true;
    if (!draining_ || outstanding_ > 0) return false;
    // Bytes that arrived before the drain and are not read yet may hold
    // requests: the reader answers them busy first.
    boost::system::error_code ec;
    return socket_.available(ec) == 0 || ec;
  }

  void BeginClose() {
    closing_ = true;
    wake_.cancel();
  }

  void CloseNow() {
    if (closed_) return;
    closed_ = true;
    closing_ = true;
    queue_.clear();
    boost::system::error_code ec;
    socket_.shutdown(tcp::socket::shutdown_both, ec);
    socket_.close(ec);
    wake_.cancel();
    CancelTimers();
  }

  void CancelTimers() {
    grace_.cancel();
    hello_timer_.cancel();
    frame_timer_.cancel();
    idle_timer_.cancel();
  }

  // Called by each coroutine as it ends; the second one closes.
  void Ended() {
    if (++ended_ < 2) return;
    closed_ = true;
    closing_ = true;
    queue_.clear();
    boost::system::error_code ec;
    socket_.close(ec);
    wake_.cancel();
    CancelTimers();
    if (on_end_) on_end_();
  }

  void StartTimers() {
    if (closed_) return;
    Touch();
    if (hello_timeout_.count() > 0 && dispatcher_.options().require_hello) {
      hello_timer_.expires_after(hello_timeout_);
      hello_timer_.async_wait(
          [self = shared_from_this()](const boost::system::error_code& error) {
            if (!error) self->OnHelloDeadline();
          });
    }
    if (idle_timeout_.count() > 0) ArmIdle(Clock::now() + idle_timeout_);
  }

  void OnHelloDeadline() {
    if (state_->authenticated || closing_) return;
    spdlog::warn("peer={} conn={} no hello within {} s: closing", state_->peer,
                 state_->id, hello_timeout_.count());
    CloseWithError(RpcError(
        RpcErrorCode::kUnauthorized,
        "no successful hello within " + std::to_string(hello_timeout_.count()) +
            " s of connecting (the server's --hello-timeout-s): send hello "
            "with the server's token as the first request"));
  }

  // After each read: a frame under way must be complete within
  // frame_timeout_ of its first byte. `completed` says whether the read
  // ended a frame, so that the partial line held now is a new one.
  void UpdateFrameDeadline(bool completed) {
    if (frame_timeout_.count() == 0) return;
    if (framer_.buffered() == 0) {
      if (frame_pending_) frame_timer_.cancel();
      frame_pending_ = false;
      return;
    }
    if (frame_pending_ && !completed) return;
    frame_pending_ = true;
    frame_timer_.expires_after(frame_timeout_);
    frame_timer_.async_wait(
        [self = shared_from_this()](const boost::system::error_code& error) {
          if (!error) self->OnFrameDeadline();
        });
  }

  void OnFrameDeadline() {
    // Superseded: the frame completed or a new one started meanwhile.
    if (!frame_pending_ || frame_timer_.expiry() > Clock::now()) return;
    spdlog::warn("peer={} conn={} request line incomplete after {} s: closing",
                 state_->peer, state_->id, frame_timeout_.count());
    CloseWithError(RpcError(
        RpcErrorCode::kLimitExceeded,
        "a request line was still incomplete " +
            std::to_string(frame_timeout_.count()) +
            " s after its first byte (the server's --frame-timeout-s): send "
            "each request as one whole line ending with \\n"));
  }

  void ArmIdle(Clock::time_point at) {
    idle_timer_.expires_at(at);
    idle_timer_.async_wait(
        [self = shared_from_this()](const boost::system::error_code& error) {
          if (!error) self->OnIdleDeadline();
        });
  }

  void OnIdleDeadline() {
    if (closed_) return;
    const Clock::time_point now = Clock::now();
    // A request still being worked on (a long job.wait) is not idleness.
    if (outstanding_ > 0 && !closing_) last_activity_ = now;
    if (now < last_activity_ + idle_timeout_) {
      ArmIdle(last_activity_ + idle_timeout_);
      return;
    }
    if (closing_ || writing_ || !queue_.empty()) {
      // Lines we cannot get rid of: the peer does not read.
      spdlog::info("peer={} conn={} not reading for {} s: disconnecting",
                   state_->peer, state_->id, idle_timeout_.count());
      CloseNow();
      return;
    }
    spdlog::info("peer={} conn={} idle for {} s: closing", state_->peer,
                 state_->id, idle_timeout_.count());
    CloseWithError(RpcError(
        RpcErrorCode::kLimitExceeded,
        "connection idle for " + std::to_string(idle_timeout_.count()) +
            " s (the server's --idle-timeout-s): closed; reconnect to send "
            "more requests"));
    // If even that line cannot be written, the next expiry disconnects.
    ArmIdle(now + idle_timeout_);
  }

  static asio::awaitable<void> Reader(std::shared_ptr<Connection> self) {
    std::vector<char> buffer(kReadChunk);
    std::vector<std::string> frames;
    auto weak = std::weak_ptr<Connection>(self);
    auto send = [weak](std::string line) {
      if (auto c = weak.lock()) c->Reply(std::move(line));
    };
    std::size_t dropped = 0;
    for (;;) {
      boost::system::error_code ec;
      const std::size_t n = co_await self->socket_.async_read_some(
          asio::buffer(buffer), asio::redirect_error(asio::use_awaitable, ec));
      if (ec || self->closed_) break;
      if (self->closing_) {
        // Nothing more is answered: read and drop until the peer closes,
        // the writer's linger expires, or too much came.
        dropped += n;
        if (dropped > kMaxDroppedBytes) break;
        continue;
      }
      self->Touch();
      frames.clear();
      const bool ok =
          self->framer_.Feed(std::string_view(buffer.data(), n), &frames);
      for (const std::string& frame : frames) {
        // Blank frames get no reply; notifications neither (the drain's
        // grace period covers those).
        if (frame.find_first_not_of(" \t\r") == std::string::npos) continue;
        if (self->draining_) {
          std::string line =
              BusyLine(frame, self->dispatcher_.options().max_depth);
          if (!line.empty()) self->Enqueue(std::move(line) + "\n");
          continue;
        }
        ++self->outstanding_;
        try {
          self->dispatcher_.HandleFrame(frame, self->state_, send);
        } catch (const std::exception& e) {
          // Not turned into an error response below: answer it here rather
          // than end the reader and leave the connection hanging.
          spdlog::error("peer={} conn={} frame not handled: {}",
                        self->state_->peer, self->state_->id, e.what());
          if (self->outstanding_ > 0) --self->outstanding_;
          self->Enqueue(Dispatcher::ErrorLine(ToRpcError(e)) + "\n");
        }
      }
      // Whether the drain is over is for the writer to tell again.
      if (self->draining_) self->wake_.cancel();
      if (!ok) {
        spdlog::warn("peer={} conn={} frame over {} bytes: closing",
                     self->state_->peer, self->state_->id,
                     self->framer_.max_frame_bytes());
        self->frame_timer_.cancel();
        self->frame_pending_ = false;
        self->CloseWithError(RpcError(
            RpcErrorCode::kLimitExceeded,
            "frame over " + std::to_string(self->framer_.max_frame_bytes()) +
                " bytes (the server's --max-frame-bytes); send smaller "
                "requests"));
        continue;
      }
      self->UpdateFrameDeadline(!frames.empty());
    }
    // The peer closed its side: the replies still due are written, then
    // the connection closes.
    if (!self->closing_) self->StartDrain(std::chrono::seconds(30));
    self->Ended();
  }

  // Moves the front of the queue (kWriteBatchLines, kWriteBatchBytes at
  // most, one line at least) into batch_ and its buffers; returns its bytes.
  std::size_t TakeWriteBatch() {
    batch_.clear();
    batch_buffers_.clear();
    std::size_t bytes = 0;
    while (
        !queue_.empty() && batch_.size() < kWriteBatchLines &&
        (batch_.empty() || bytes + queue_.front().size() <= kWriteBatchBytes)) {
      bytes += queue_.front().size();
      batch_.push_back(std::move(queue_.front()));
      queue_.pop_front();
    }
    for (const std::string& line : batch_) {
      batch_buffers_.push_back(asio::buffer(line));
    }
    return bytes;
  }

  static asio::awaitable<void> Writer(std::shared_ptr<Connection> self) {
    for (;;) {
      if (self->queue_.empty()) {
        if (self->Done()) break;
        boost::system::error_code ec;
        co_await self->wake_.async_wait(
            asio::redirect_error(asio::use_awaitable, ec));
        continue;
      }
      const std::size_t bytes = self->TakeWriteBatch();
      boost::system::error_code ec;
      self->writing_ = true;
      co_await asio::async_write(self->socket_, self->batch_buffers_,
                                 asio::redirect_error(asio::use_awaitable, ec));
      self->writing_ = false;
      self->queued_bytes_ -= std::min(self->queued_bytes_, bytes);
      if (ec) {
        self->CloseNow();
        break;
      }
      self->Touch();
    }
    // Nothing more is written; the reader drops what still comes.
    self->closing_ = true;
    if (!self->closed_) {
      boost::system::error_code ec;
      self->socket_.shutdown(tcp::socket::shutdown_send, ec);
      // The peer has 1 s to close its side after our EOF; until then what
      // it sends is read and dropped (by the reader while it runs, else
      // here), so that closing with unread bytes does not reset the
      // connection before the peer has read our last line.
      self->grace_.expires_after(kLinger);
      self->grace_.async_wait([self](const boost::system::error_code& error) {
        boost::system::error_code ignored;
        if (!error) self->socket_.cancel(ignored);
      });
      if (self->ended_ == 1) {
        std::vector<char> sink(4096);
        std::size_t dropped = 0;
        while (dropped <= kMaxDroppedBytes) {
          const std::size_t n = co_await self->socket_.async_read_some(
              asio::buffer(sink),
              asio::redirect_error(asio::use_awaitable, ec));
          if (ec) break;
          dropped += n;
        }
      }
    }
    self->Ended();
  }

  Strand strand_;
  tcp::socket socket_;
  asio::steady_timer wake_;   // wakes the writer
  asio::steady_timer grace_;  // the drain's grace, then the linger
  asio::steady_timer hello_timer_;
  asio::steady_timer frame_timer_;
  asio::steady_timer idle_timer_;
  LineFramer framer_;
  const std::size_t max_output_bytes_;
  const std::chrono::seconds hello_timeout_;  // 0: none
  const std::chrono::seconds frame_timeout_;  // 0: none
  const std::chrono::seconds idle_timeout_;   // 0: none
  Dispatcher& dispatcher_;
  std::shared_ptr<ConnectionState> state_;
  std::deque<std::string> queue_;
  std::size_t queued_bytes_ = 0;
  std::vector<std::string> batch_;  // the lines being written
  std::vector<asio::const_buffer> batch_buffers_;
  bool writing_ = false;         // lines are being written
  bool closing_ = false;         // close once the queue is written
  bool draining_ = false;        // close once the replies due are written
  std::size_t outstanding_ = 0;  // frames read and not answered yet
  bool frame_pending_ = false;   // frame_timer_ runs for a partial line
  Clock::time_point last_activity_ = Clock::now();  // a byte read or written
  bool closed_ = false;
  int ended_ = 0;
  std::function<void()> on_end_;
};

}  // namespace

struct TcpServer::Impl : std::enable_shared_from_this<TcpServer::Impl> {
  Impl(const TcpServerOptions& o, Dispatcher& d, Service& s)
      : options(o), dispatcher(d), service(s), acceptor(io), signals(io) {}

  TcpServerOptions options;
  Dispatcher& dispatcher;
  Service& service;
  asio::io_context io;
  tcp::acceptor acceptor;
  asio::signal_set signals;
  std::uint16_t port = 0;
  std::atomic<bool> stopping{false};
  std::mutex mutex;
  std::map<std::uint64_t, std::weak_ptr<Connection>> connections;
  std::uint64_t next_connection = 1;
  // Bounds the drain after a stop; cancelled once every connection closed.
  std::shared_ptr<asio::steady_timer> deadline;

  // On the io_context.
  void CancelDeadlineIfDrained() {
    bool open = false;
    {
      std::lock_guard<std::mutex> lock(mutex);
      open = !connections.empty();
    }
    if (!open && deadline) deadline->cancel();
  }

  asio::awaitable<void> Accept() {
    for (;;) {
      boost::system::error_code ec;
      tcp::socket socket = co_await acceptor.async_accept(
          asio::make_strand(io), asio::redirect_error(asio::use_awaitable, ec));
      if (ec) {
        if (stopping || ec == asio::error::operation_aborted) break;
        spdlog::warn("accept failed: {}", ec.message());
        continue;
      }
      std::size_t open = 0;
      std::uint64_t id = 0;
      {
        std::lock_guard<std::mutex> lock(mutex);
        open = connections.size();
        id = next_connection++;
      }
      if (open >= options.max_connections) {
        asio::co_spawn(io, Refuse(std::move(socket)), asio::detached);
        continue;
      }
      // Replies are small lines: send them at once, not after delayed ACKs.
      socket.set_option(tcp::no_delay(true), ec);
      EnableKeepalive(socket);
      auto strand = asio::make_strand(io);
      auto connection = std::make_shared<Connection>(std::move(socket), strand,
                                                     id, options, dispatcher);
      {
        std::lock_guard<std::mutex> lock(mutex);
        connections[id] = connection;
      }
      service.AttachConnection(id, connection);
      spdlog::info("peer={} conn={} connected", connection->state()->peer, id);
      auto self = shared_from_this();
      const std::string peer = connection->state()->peer;
      connection->Begin([self, id, peer] {
        {
          std::lock_guard<std::mutex> lock(self->mutex);
          self->connections.erase(id);
        }
        self->service.DetachConnection(id);
        spdlog::info("peer={} conn={} disconnected", peer, id);
        if (self->stopping) {
          asio::post(self->io, [self] { self->CancelDeadlineIfDrained(); });
        }
      });
    }
  }

  asio::awaitable<void> Refuse(tcp::socket socket) {
    spdlog::warn("refusing a connection: {} open (--max-connections)",
                 options.max_connections);
    const std::string line =
        Dispatcher::ErrorLine(RpcError(
            RpcErrorCode::kLimitExceeded,
            "too many connections (the limit is " +
                std::to_string(options.max_connections) + "); retry later")) +
        "\n";
    boost::system::error_code ec;
    co_await asio::async_write(socket, asio::buffer(line),
                               asio::redirect_error(asio::use_awaitable, ec));
    socket.shutdown(tcp::socket::shutdown_both, ec);
    socket.close(ec);
  }

  void StopOnIo() {
    if (stopping.exchange(true)) return;
    spdlog::info("stopping: no new connections, draining the open ones");
    boost::system::error_code ec;
    acceptor.close(ec);
    signals.cancel(ec);
    // A job.wait would outlast the drain: answered now, its reply is among
    // those the connections still write.
    service.BeginDrain();
    // Let replies in flight arrive, then close every connection after its
    // queue is written.
    auto timer = std::make_shared<asio::steady_timer>(io);
    timer->expires_after(std::chrono::milliseconds(200));
    timer->async_wait(
        [self = shared_from_this(), timer](const boost::system::error_code&) {
          std::vector<std::shared_ptr<Connection>> open;
          {
            std::lock_guard<std::mutex> lock(self->mutex);
            for (auto& [id, weak] : self->connections) {
              if (auto c = weak.lock()) open.push_back(c);
            }
          }
          for (auto& c : open) c->Drain(std::chrono::seconds(1));
          // Nothing to drain: do not wait for the deadline.
          if (open.empty() && self->deadline) self->deadline->cancel();
        });
    // A peer that does not read its replies does not hold the exit up.
    deadline = std::make_shared<asio::steady_timer>(io);
    deadline->expires_after(std::chrono::seconds(5));
    deadline->async_wait([this](const boost::system::error_code& ec) {
      if (ec) return;
      bool open = false;
      {
        std::lock_guard<std::mutex> lock(mutex);
        open = !connections.empty();
      }
      if (open) {
        spdlog::warn("connections still open after 5 s: closing them");
        io.stop();
      }
    });
  }
};

TcpServer::TcpServer(const TcpServerOptions& options, Dispatcher& dispatcher,
                     Service& service)
    : impl_(std::make_shared<Impl>(options, dispatcher, service)) {}

TcpServer::~TcpServer() { impl_->io.stop(); }

void TcpServer::Start() {
  const tcp::endpoint endpoint = ParseListen(impl_->options.listen);
  boost::system::error_code ec;
  impl_->acceptor.open(endpoint.protocol(), ec);
  if (!ec) impl_->acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) impl_->acceptor.bind(endpoint, ec);
  if (!ec)
    impl_->acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw IoError("cannot listen on " + impl_->options.listen + ": " +
                  ec.message());
  }
  impl_->port = impl_->acceptor.local_endpoint().port();
  if (!impl_->options.port_file.empty()) {
    const std::string tmp = impl_->options.port_file + ".tmp";
    {
      std::ofstream out(tmp, std::ios::trunc);
      out << impl_->port << "\n";
      if (!out) throw IoError("cannot write the port file " + tmp);
    }
    if (std::rename(tmp.c_str(), impl_->options.port_file.c_str()) != 0) {
      throw IoError("cannot write the port file " + impl_->options.port_file);
    }
  }
  spdlog::info("listening on {}:{}", endpoint.address().to_string(),
               impl_->port);
  if (impl_->options.handle_signals) {
    impl_->signals.add(SIGTERM);
    impl_->signals.add(SIGINT);
    impl_->signals.async_wait(
        [impl = impl_](const boost::system::error_code& error, int signal) {
          if (error) return;
          spdlog::info("signal {}: shutting down", signal);
          impl->StopOnIo();
        });
  }
  impl_->service.SetShutdownHandler([weak = std::weak_ptr<Impl>(impl_)] {
    if (auto impl = weak.lock()) {
      asio::post(impl->io, [impl] { impl->StopOnIo(); });
    }
  });
  asio::co_spawn(impl_->io, impl_->Accept(), asio::detached);
}

std::uint16_t TcpServer::port() const { return impl_->port; }

void TcpServer::Run() {
  const int n = std::max(1, impl_->options.io_threads);
  std::vector<std::thread> threads;
  for (int i = 1; i < n; ++i) {
    threads.emplace_back([this] { impl_->io.run(); });
  }
  impl_->io.run();
  for (std::thread& t : threads) t.join();
  impl_->service.SetShutdownHandler({});
}

void TcpServer::Stop() {
  asio::post(impl_->io, [impl = impl_] { impl->StopOnIo(); });
}

}  // namespace sigmad::server
