// One connection of the TCP transport (tcp_server.h): a reader coroutine
// that cuts NDJSON frames and hands them to the dispatcher, a writer
// coroutine that sends the reply lines in gathered writes, and the hello,
// frame and idle deadlines as timers, all on the connection's strand. Over
// TLS (connection_stream.h) the reader first completes the handshake, within
// the hello deadline (else the frame deadline); the writer waits for it.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "asio.h"  // first: <utility> before Asio
#include "connection_stream.h"
#include "job_runner.h"
#include "sigmad/proto/dispatcher.h"
#include "sigmad/proto/framing.h"
#include "tcp_server.h"

namespace sigmad::server {

// One connection. Everything but the public entry points runs on strand_.
// The reader dispatches frames; the writer writes queue_; three timers hold
// the deadlines. The reader reads until the end: once the connection is
// closing it drops what the peer still sends, so that the close does not
// reset the connection before the peer has read the last line. The socket
// closes when both coroutines have ended, and every timer is cancelled then
// (each pending wait holds a reference to the connection).
class TcpConnection : public NotificationSink,
                      public std::enable_shared_from_this<TcpConnection> {
 public:
  using Strand = asio::strand<asio::io_context::executor_type>;

  // `tls`: the server's TLS context, or null for plain TCP.
  TcpConnection(asio::ip::tcp::socket socket, asio::ssl::context* tls,
                Strand strand, std::uint64_t id,
                const TcpServerOptions& options, Dispatcher& dispatcher);

  const std::shared_ptr<ConnectionState>& state() const { return state_; }

  void Begin(std::function<void()> on_end);

  // Any thread.
  void SendLine(std::string line) override;

  // Any thread: stop reading, write what is queued, then close.
  void CloseAfterFlush();

  // Any thread: dispatch no more frames; for `grace` every frame read is
  // answered busy and the replies still due are written, then the
  // connection closes (at once once no reply is due, if the peer closed
  // its side).
  void Drain(std::chrono::milliseconds grace);

 private:
  using Clock = std::chrono::steady_clock;

  void Touch() { last_activity_ = Clock::now(); }

  void Enqueue(std::string line);

  // The outcome of a frame read: its reply line, or empty when it owes none
  // (a notification). Either way the frame is no longer outstanding, so a
  // notification cannot keep the connection from closing. A reply made on
  // the strand (an update run where it was read) is queued at once, so the
  // replies of one read go out in one write.
  void Reply(std::string line);

  void Answered(std::string line);

  // The transport's own error (id null), then the close.
  void CloseWithError(const RpcError& error);

  void StartDrain(std::chrono::milliseconds grace);

  // The writer may stop once the queue is empty.
  bool Done() const;

  void BeginClose();

  void CloseNow();

  void CancelTimers();

  // Called by each coroutine as it ends; the second one closes.
  void Ended();

  void StartTimers();

  void OnHelloDeadline();

  // After each read: a frame under way must be complete within
  // frame_timeout_ of its first byte. `completed` says whether the read
  // ended a frame, so that the partial line held now is a new one.
  void UpdateFrameDeadline(bool completed);

  void OnFrameDeadline();

  void ArmIdle(Clock::time_point at);

  void OnIdleDeadline();

  // Where the dispatcher sends a frame's outcome: to the strand, while the
  // connection is there.
  struct ReplySender {
    std::weak_ptr<TcpConnection> connection;
    void operator()(std::string line) const;
  };
  // One frame read: dispatched, or answered busy while draining.
  void Dispatch(const std::string& frame, const ReplySender& send);
  // The peer sent a line over --max-frame-bytes: the error, then the close.
  void RefuseLongFrame();

  // The TLS handshake (at once over plain TCP): false, said why, and the
  // connection closed if it failed or took too long.
  static asio::awaitable<bool> Secure(std::shared_ptr<TcpConnection> self);
  void OnHandshakeDeadline();

  static asio::awaitable<void> Reader(std::shared_ptr<TcpConnection> self);

  // Moves the front of the queue (kWriteBatchLines, kWriteBatchBytes at
  // most, one line at least) into batch_ and its buffers; returns its bytes.
  std::size_t TakeWriteBatch();

  static asio::awaitable<void> Writer(std::shared_ptr<TcpConnection> self);

  Strand strand_;
  ConnectionStream stream_;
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
  bool secured_ = false;         // the TLS handshake is done (or no TLS)
  bool writing_ = false;         // lines are being written
  bool closing_ = false;         // close once the queue is written
  bool draining_ = false;        // close once the replies due are written
  std::size_t outstanding_ = 0;  // frames read and not answered yet
  bool frame_pending_ = false;   // frame_timer_ runs for a partial line
  bool requested_ = false;       // a frame other than a blank line was read
  bool reader_ended_ = false;    // no more frames will be read
  Clock::time_point last_activity_ = Clock::now();  // a byte read or written
  bool closed_ = false;
  int ended_ = 0;
  std::function<void()> on_end_;
};

}  // namespace sigmad::server
