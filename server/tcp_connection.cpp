#include "tcp_connection.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <string_view>

#include "server_tls.h"
#include "sigmad/error.h"
#include "sigmad/proto/json_limits.h"

namespace sigmad::server {
namespace {

using asio::ip::tcp;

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

}  // namespace

TcpConnection::TcpConnection(tcp::socket socket, asio::ssl::context* tls,
                             Strand strand, std::uint64_t id,
                             const TcpServerOptions& options,
                             Dispatcher& dispatcher)
    : strand_(std::move(strand)),
      stream_(std::move(socket), tls),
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
  const tcp::endpoint remote = stream_.socket().remote_endpoint(ec);
  state_->peer =
      ec ? "?"
         : remote.address().to_string() + ":" + std::to_string(remote.port());
  wake_.expires_at(Clock::time_point::max());
}

void TcpConnection::Begin(std::function<void()> on_end) {
  on_end_ = std::move(on_end);
  auto self = shared_from_this();
  asio::post(strand_, [self] { self->StartTimers(); });
  asio::co_spawn(strand_, Reader(self), asio::detached);
  asio::co_spawn(strand_, Writer(self), asio::detached);
}

void TcpConnection::SendLine(std::string line) {
  line.push_back('\n');
  asio::post(strand_,
             [self = shared_from_this(), line = std::move(line)]() mutable {
               self->Enqueue(std::move(line));
             });
}

void TcpConnection::CloseAfterFlush() {
  asio::post(strand_, [self = shared_from_this()] { self->BeginClose(); });
}

void TcpConnection::Drain(std::chrono::milliseconds grace) {
  asio::post(strand_,
             [self = shared_from_this(), grace] { self->StartDrain(grace); });
}

void TcpConnection::Enqueue(std::string line) {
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

void TcpConnection::Reply(std::string line) {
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

void TcpConnection::Answered(std::string line) {
  if (outstanding_ > 0) --outstanding_;
  if (line.empty()) {
    wake_.cancel();  // the drain may be over
    return;
  }
  Enqueue(std::move(line));
}

void TcpConnection::CloseWithError(const RpcError& error) {
  if (closing_ || closed_) return;
  Enqueue(Dispatcher::ErrorLine(error) + "\n");
  closing_ = true;
  wake_.cancel();
}

void TcpConnection::StartDrain(std::chrono::milliseconds grace) {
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

bool TcpConnection::Done() const {
  if (closing_ || closed_) return true;
  // While draining, every frame read is answered busy until the grace
  // ends; only a peer that closed its side can send none.
  return draining_ && outstanding_ == 0 && reader_ended_;
}

void TcpConnection::BeginClose() {
  closing_ = true;
  wake_.cancel();
}

void TcpConnection::CloseNow() {
  if (closed_) return;
  closed_ = true;
  closing_ = true;
  queue_.clear();
  stream_.ShutdownAndClose();
  wake_.cancel();
  CancelTimers();
}

void TcpConnection::CancelTimers() {
  grace_.cancel();
  hello_timer_.cancel();
  frame_timer_.cancel();
  idle_timer_.cancel();
}

void TcpConnection::Ended() {
  if (++ended_ < 2) return;
  closed_ = true;
  closing_ = true;
  queue_.clear();
  stream_.Close();
  wake_.cancel();
  CancelTimers();
  if (on_end_) on_end_();
}

void TcpConnection::StartTimers() {
  if (closed_) return;
  Touch();
  if (hello_timeout_.count() > 0) {
    hello_timer_.expires_after(hello_timeout_);
    hello_timer_.async_wait(
        [self = shared_from_this()](const boost::system::error_code& error) {
          if (!error) self->OnHelloDeadline();
        });
  }
  if (idle_timeout_.count() > 0) ArmIdle(Clock::now() + idle_timeout_);
}

void TcpConnection::OnHelloDeadline() {
  // A TLS handshake still under way has its own deadline.
  if (closing_ || !secured_) return;
  if (!dispatcher_.options().require_hello) {
    if (requested_) return;
    spdlog::warn("peer={} conn={} no request within {} s: closing",
                 state_->peer, state_->id, hello_timeout_.count());
    CloseWithError(RpcError(
        RpcErrorCode::kLimitExceeded,
        "no request within " + std::to_string(hello_timeout_.count()) +
            " s of connecting (the server's --hello-timeout-s): closed; "
            "connect when there is a request to send"));
    return;
  }
  if (state_->authenticated) return;
  spdlog::warn("peer={} conn={} no hello within {} s: closing", state_->peer,
               state_->id, hello_timeout_.count());
  CloseWithError(RpcError(
      RpcErrorCode::kUnauthorized,
      "no successful hello within " + std::to_string(hello_timeout_.count()) +
          " s of connecting (the server's --hello-timeout-s): send hello "
          "with the server's token as the first request"));
}

void TcpConnection::UpdateFrameDeadline(bool completed) {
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

void TcpConnection::OnFrameDeadline() {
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

void TcpConnection::ArmIdle(Clock::time_point at) {
  idle_timer_.expires_at(at);
  idle_timer_.async_wait(
      [self = shared_from_this()](const boost::system::error_code& error) {
        if (!error) self->OnIdleDeadline();
      });
}

void TcpConnection::OnIdleDeadline() {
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

void TcpConnection::ReplySender::operator()(std::string line) const {
  if (auto c = connection.lock()) c->Reply(std::move(line));
}

void TcpConnection::Dispatch(const std::string& frame,
                             const ReplySender& send) {
  // Blank frames get no reply; notifications neither (the drain's grace
  // period covers those).
  if (frame.find_first_not_of(" \t\r") == std::string::npos) return;
  if (!requested_) {
    requested_ = true;
    if (!dispatcher_.options().require_hello) hello_timer_.cancel();
  }
  if (draining_) {
    std::string line = BusyLine(frame, dispatcher_.options().max_depth);
    if (!line.empty()) Enqueue(std::move(line) + "\n");
    return;
  }
  ++outstanding_;
  try {
    dispatcher_.HandleFrame(frame, state_, send);
  } catch (const std::exception& e) {
    // Not turned into an error response below: answer it here rather than
    // end the reader and leave the connection hanging.
    spdlog::error("peer={} conn={} frame not handled: {}", state_->peer,
                  state_->id, e.what());
    if (outstanding_ > 0) --outstanding_;
    Enqueue(Dispatcher::ErrorLine(ToRpcError(e)) + "\n");
  }
}

void TcpConnection::RefuseLongFrame() {
  spdlog::warn("peer={} conn={} frame over {} bytes: closing", state_->peer,
               state_->id, framer_.max_frame_bytes());
  frame_timer_.cancel();
  frame_pending_ = false;
  CloseWithError(RpcError(
      RpcErrorCode::kLimitExceeded,
      "frame over " + std::to_string(framer_.max_frame_bytes()) +
          " bytes (the server's --max-frame-bytes); send smaller requests"));
}

asio::awaitable<bool> TcpConnection::Secure(
    std::shared_ptr<TcpConnection> self) {
  if (!self->stream_.tls()) {
    self->secured_ = true;
    co_return true;
  }
  const std::chrono::seconds limit = self->hello_timeout_.count() > 0
                                         ? self->hello_timeout_
                                         : self->frame_timeout_;
  if (limit.count() > 0) {
    self->frame_timer_.expires_after(limit);
    self->frame_timer_.async_wait(
        [self](const boost::system::error_code& error) {
          if (!error) self->OnHandshakeDeadline();
        });
  }
  boost::system::error_code ec;
  co_await self->stream_.Handshake(ec);
  if (limit.count() > 0) self->frame_timer_.cancel();
  if (self->closed_) co_return false;
  if (ec) {
    const std::string why = TlsFailure(ec, self->stream_.tls_session());
    if (ec == asio::error::eof || ec == asio::ssl::error::stream_truncated) {
      spdlog::info("peer={} conn={} TLS handshake not completed: {}",
                   self->state_->peer, self->state_->id, why);
    } else {
      spdlog::warn("peer={} conn={} TLS handshake failed: {}: closing",
                   self->state_->peer, self->state_->id, why);
    }
    self->CloseNow();
    co_return false;
  }
  self->secured_ = true;
  self->Touch();
  self->wake_.cancel();  // the writer may write
  co_return true;
}

void TcpConnection::OnHandshakeDeadline() {
  if (secured_ || closed_) return;
  spdlog::warn(
      "peer={} conn={} TLS handshake not completed within {} s: "
      "closing",
      state_->peer, state_->id,
      (hello_timeout_.count() > 0 ? hello_timeout_ : frame_timeout_).count());
  CloseNow();
}

asio::awaitable<void> TcpConnection::Reader(
    std::shared_ptr<TcpConnection> self) {
  if (!co_await Secure(self)) {
    self->reader_ended_ = true;
    self->Ended();
    co_return;
  }
  std::vector<char> buffer(kReadChunk);
  std::vector<std::string> frames;
  const ReplySender send{self};
  std::size_t dropped = 0;
  for (;;) {
    boost::system::error_code ec;
    const std::size_t n =
        co_await self->stream_.ReadSome(asio::buffer(buffer), ec);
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
    for (const std::string& frame : frames) self->Dispatch(frame, send);
    // Whether the drain is over is for the writer to tell again.
    if (self->draining_) self->wake_.cancel();
    if (!ok) {
      self->RefuseLongFrame();
      continue;
    }
    self->UpdateFrameDeadline(!frames.empty());
  }
  // The peer closed its side: the replies still due are written, then
  // the connection closes.
  self->reader_ended_ = true;
  if (!self->closing_) self->StartDrain(std::chrono::seconds(30));
  self->wake_.cancel();
  self->Ended();
}

std::size_t TcpConnection::TakeWriteBatch() {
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

asio::awaitable<void> TcpConnection::Writer(
    std::shared_ptr<TcpConnection> self) {
  // Nothing goes out before the TLS handshake is done; a connection that
  // closes before has nothing it can send.
  while (!self->secured_) {
    if (self->closing_ || self->closed_) {
      self->CloseNow();
      self->Ended();
      co_return;
    }
    boost::system::error_code ec;
    co_await self->wake_.async_wait(
        asio::redirect_error(asio::use_awaitable, ec));
  }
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
    co_await self->stream_.Write(self->batch_buffers_, ec);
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
    self->stream_.ShutdownSend();
    // The peer has 1 s to close its side after our EOF; until then what
    // it sends is read and dropped (by the reader while it runs, else
    // here), so that closing with unread bytes does not reset the
    // connection before the peer has read our last line.
    self->grace_.expires_after(kLinger);
    self->grace_.async_wait([self](const boost::system::error_code& error) {
      if (!error) self->stream_.Cancel();
    });
    if (self->ended_ == 1) {
      std::vector<char> sink(4096);
      std::size_t dropped = 0;
      while (dropped <= kMaxDroppedBytes) {
        const std::size_t n =
            co_await self->stream_.ReadSome(asio::buffer(sink), ec);
        if (ec) break;
        dropped += n;
      }
    }
  }
  self->Ended();
}

}  // namespace sigmad::server
