// The JSON-RPC 2.0 core of the server, free of any transport: frames in,
// response lines out (PROTOCOL.md). Thread-safe; it runs no threads.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "sigmad/proto/json_limits.h"
#include "sigmad/proto/rpc_error.h"

namespace sigmad {

// What the dispatcher knows of one connection; the transport owns it.
struct ConnectionState {
  std::uint64_t id = 0;
  std::atomic<bool> authenticated{false};  // set by the hello handler
  std::string peer;
};

// Delivers exactly one outcome of a call. Copyable: all copies share one
// call, the first outcome wins and later ones are ignored. If every copy is
// destroyed without an outcome, the call is answered with -32603 ("the
// handler gave no response"). Any thread may answer, at any time.
class Responder {
 public:
  // `deliver` is called once: with the response line (no '\n'), or with an
  // empty string for a notification (whose outcome is dropped).
  Responder(nlohmann::json id, bool notification,
            std::function<void(std::string line)> deliver);

  void Result(const nlohmann::json& result);
  // The same with the result written already, as DumpLine writes it: a
  // reply built without a DOM. The line is built in `result_json`'s buffer
  // (reserve 64 bytes more than it holds, and no allocation is made).
  void ResultText(std::string result_json);
  void Error(const RpcError& e);
  // Converts via ToRpcError.
  void Fail(std::exception_ptr e);

  // Whether an outcome was delivered already.
  bool answered() const;
  bool notification() const;
  const nlohmann::json& id() const;

 private:
  struct State;
  std::shared_ptr<State> state_;
};

using Handler = std::function<void(
    const nlohmann::json& params,
    const std::shared_ptr<ConnectionState>& connection, Responder responder)>;

// Tried on a frame before it is parsed (when the connection may call every
// method): either takes the frame, returns true and calls `send` exactly
// once as HandleFrame does, or returns false having done nothing, and the
// frame takes the strict path. It must answer every frame it takes as the
// strict path would, byte for byte (update_frame.h).
using FrameFastPath = std::function<bool(
    std::string_view frame, const std::shared_ptr<ConnectionState>& connection,
    std::function<void(std::string)>& send)>;

struct DispatcherOptions {
  int max_depth = kDefaultMaxDepth;
  std::size_t max_batch = 1000;
  // A token is configured: only public methods (hello) are answered until
  // the connection is authenticated.
  bool require_hello = false;
};

class Dispatcher {
 public:
  explicit Dispatcher(DispatcherOptions options = {});

  // `public_method`: answered before a successful hello (with
  // require_hello, only those are; hello must be one). Replaces a handler
  // registered under the same name. Safe to call concurrently with
  // HandleFrame.
  void Register(std::string method, Handler handler,
                bool public_method = false);

  // Replaces the fast path (null: none). Safe to call concurrently with
  // HandleFrame.
  void SetFastPath(FrameFastPath fast_path);

  // One frame (a line without '\n'). Calls send(line) exactly once, possibly
  // later and from another thread: with the response line (a batch's
  // responses as one array line, in request order, once all are in), or
  // with an empty string once the frame is done and owes no response (a
  // notification, an all-notification batch, an empty/whitespace-only
  // frame), so that a transport can count the frames still in flight.
  // Parse errors → one error response with id null. Handlers get
  // params {} when absent and may answer synchronously or later;
  // exceptions thrown synchronously by a handler become error responses.
  // Unauthenticated calls of non-public methods when require_hello →
  // -32003 unauthorized. A non-blank frame is offered to the fast path
  // first.
  void HandleFrame(std::string_view frame,
                   const std::shared_ptr<ConnectionState>& connection,
                   std::function<void(std::string)> send);

  // A notification line {"jsonrpc":"2.0","method":...,"params":...}.
  static std::string Notification(const std::string& method,
                                  const nlohmann::json& params);
  // {"jsonrpc":"2.0","id":id,"error":e} as a line (for the transport's own
  // errors, e.g. a frame over the limit: id null).
  static std::string ErrorLine(const RpcError& e,
                               const nlohmann::json& id = nullptr);

  const DispatcherOptions& options() const { return options_; }

 private:
  struct Entry {
    Handler handler;
    bool public_method = false;
  };

  // Runs one request of a frame; done(response line) once, with an empty
  // string for no response.
  void Call(const nlohmann::json& request,
            const std::shared_ptr<ConnectionState>& connection,
            std::function<void(std::string)> done);
  // Whether the fast path took the frame.
  bool TryFastPath(std::string_view frame,
                   const std::shared_ptr<ConnectionState>& connection,
                   std::function<void(std::string)>& send);

  DispatcherOptions options_;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, std::shared_ptr<const Entry>> handlers_;
  // Every frame reads the fast path: a plain load, no lock and no count of
  // references to write to. Each one set stays until the dispatcher goes,
  // so a frame may still run one just replaced.
  std::atomic<const FrameFastPath*> fast_path_{nullptr};
  std::vector<std::unique_ptr<const FrameFastPath>> fast_paths_;
};

// Serialises a response or notification (invalid UTF-8 in strings is
// replaced, never thrown).
std::string DumpLine(const nlohmann::json& value);

}  // namespace sigmad
