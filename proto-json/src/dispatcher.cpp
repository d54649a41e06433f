#include "sigmad/proto/dispatcher.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <string_view>
#include <utility>
#include <vector>

namespace sigmad {
namespace {

using nlohmann::json;

json ErrorResponse(const RpcError& e, const json& id) {
  return {{"jsonrpc", "2.0"}, {"id", id}, {"error", e.ToJson()}};
}

RpcError InvalidRequest(const std::string& what) {
  return RpcError(RpcErrorCode::kInvalidRequest, "invalid request: " + what);
}

bool ValidId(const json& id) {
  return id.is_string() || id.is_number() || id.is_null();
}

bool Blank(std::string_view frame) {
  return frame.find_first_not_of(" \t\r\n") == std::string_view::npos;
}

}  // namespace

std::string DumpLine(const json& value) {
  return value.dump(-1, ' ', false, json::error_handler_t::replace);
}

// ---------------------------------------------------------------- Responder

struct Responder::State {
  json id;
  bool notification = false;
  std::function<void(std::string)> deliver;
  std::atomic<bool> done{false};

  void Deliver(std::string line) {
    if (done.exchange(true)) return;
    deliver(notification ? std::string() : std::move(line));
  }

  // {"id":...,"jsonrpc":"2.0","result":...}: the members in the order
  // DumpLine writes them (sorted), so the line is the same as the DOM's.
  // Built in the result's own buffer: with room for the rest reserved in
  // it, the line costs no allocation.
  std::string ResultLine(std::string result_json) const {
    constexpr std::string_view kOpen = R"({"id":)";
    constexpr std::string_view kMembers = R"(,"jsonrpc":"2.0","result":)";
    std::array<char, 64> buffer;  // an integer id's head, on the stack
    std::string dumped;
    std::string_view head;
    if (id.is_number_unsigned()) {
      char* end = std::copy(kOpen.begin(), kOpen.end(), buffer.data());
      end = std::to_chars(end, buffer.data() + 32, id.get<std::uint64_t>()).ptr;
      end = std::copy(kMembers.begin(), kMembers.end(), end);
      head = std::string_view(buffer.data(),
                              static_cast<std::size_t>(end - buffer.data()));
    } else {
      dumped = std::string(kOpen) + DumpLine(id) + std::string(kMembers);
      head = dumped;
    }
    result_json.insert(0, head);
    result_json += '}';
    return result_json;
  }

  ~State() {
    if (done.load()) return;
    try {
      Deliver(DumpLine(ErrorResponse(
          RpcError(RpcErrorCode::kInternalError,
                   "internal error: the handler gave no response"),
          id)));
    } catch (...) {
      // A destructor must not throw; the transport is gone.
    }
  }
};

Responder::Responder(json id, bool notification,
                     std::function<void(std::string line)> deliver)
    : state_(std::make_shared<State>()) {
  state_->id = std::move(id);
  state_->notification = notification;
  state_->deliver = std::move(deliver);
}

void Responder::Result(const json& result) {
  if (state_->done.load()) return;
  state_->Deliver(state_->notification ? std::string()
                                       : state_->ResultLine(DumpLine(result)));
}

void Responder::ResultText(std::string result_json) {
  if (state_->done.load()) return;
  state_->Deliver(state_->notification
                      ? std::string()
                      : state_->ResultLine(std::move(result_json)));
}

void Responder::Error(const RpcError& e) {
  if (state_->done.load()) return;
  state_->Deliver(state_->notification
                      ? std::string()
                      : DumpLine(ErrorResponse(e, state_->id)));
}

void Responder::Fail(std::exception_ptr e) {
  if (state_->done.load()) return;
  Error(ToRpcError(std::move(e)));
}

bool Responder::answered() const { return state_->done.load(); }
bool Responder::notification() const { return state_->notification; }
const json& Responder::id() const { return state_->id; }

// --------------------------------------------------------------- Dispatcher

Dispatcher::Dispatcher(DispatcherOptions options)
    : options_(std::move(options)) {}

void Dispatcher::SetFastPath(FrameFastPath fast_path) {
  std::lock_guard lock(mutex_);
  const FrameFastPath* current = nullptr;
  if (fast_path) {
    fast_paths_.push_back(
        std::make_unique<const FrameFastPath>(std::move(fast_path)));
    current = fast_paths_.back().get();
  }
  fast_path_.store(current, std::memory_order_release);
}

bool Dispatcher::TryFastPath(std::string_view frame,
                             const std::shared_ptr<ConnectionState>& connection,
                             std::function<void(std::string)>& send) {
  // Before a hello the strict path tells what may be called.
  if (options_.require_hello && !connection->authenticated.load()) {
    return false;
  }
  const FrameFastPath* fast_path = fast_path_.load(std::memory_order_acquire);
  return fast_path != nullptr && (*fast_path)(frame, connection, send);
}

void Dispatcher::Register(std::string method, Handler handler,
                          bool public_method) {
  auto entry =
      std::make_shared<const Entry>(Entry{std::move(handler), public_method});
  std::lock_guard lock(mutex_);
  handlers_[std::move(method)] = std::move(entry);
}

std::string Dispatcher::Notification(const std::string& method,
                                     const json& params) {
  return DumpLine({{"jsonrpc", "2.0"}, {"method", method}, {"params", params}});
}

std::string Dispatcher::ErrorLine(const RpcError& e, const json& id) {
  return DumpLine(ErrorResponse(e, id));
}

void Dispatcher::Call(const json& request,
                      const std::shared_ptr<ConnectionState>& connection,
                      std::function<void(std::string)> done) {
  // The envelope; an invalid one is answered even without an id.
  json id = nullptr;
  const auto invalid = [&](const std::string& what) {
    done(DumpLine(ErrorResponse(InvalidRequest(what), id)));
  };
  if (!request.is_object()) {
    return invalid("expected a request object, got " +
                   std::string(request.type_name()));
  }
  const auto id_it = request.find("id");
  const bool notification = id_it == request.end();
  if (!notification) {
    if (!ValidId(*id_it)) {
      return invalid("\"id\" must be a string, a number or null");
    }
    id = *id_it;
  }
  for (const auto& [key, value] : request.items()) {
    if (key != "jsonrpc" && key != "method" && key != "params" && key != "id") {
      return invalid("unknown member \"" + key +
                     "\" (a request has jsonrpc, method, params, id)");
    }
  }
  const auto version = request.find("jsonrpc");
  if (version == request.end() || !version->is_string() ||
      version->get_ref<const std::string&>() != "2.0") {
    return invalid("\"jsonrpc\" must be \"2.0\"");
  }
  const auto method_it = request.find("method");
  if (method_it == request.end() || !method_it->is_string()) {
    return invalid("\"method\" must be a string");
  }
  const auto params_it = request.find("params");
  if (params_it != request.end() && !params_it->is_object() &&
      !params_it->is_array()) {
    return invalid("\"params\" must be an object or an array");
  }
  const std::string& method = method_it->get_ref<const std::string&>();

  std::shared_ptr<const Entry> entry;
  {
    std::lock_guard lock(mutex_);
    if (const auto it = handlers_.find(method); it != handlers_.end()) {
      entry = it->second;
    }
  }
  const auto fail = [&](const RpcError& e) {
    done(notification ? std::string() : DumpLine(ErrorResponse(e, id)));
  };
  if (entry == nullptr) {
    return fail(RpcError(RpcErrorCode::kMethodNotFound,
                         "method not found: \"" + method + "\"",
                         {{"method", method}}));
  }
  if (options_.require_hello && !entry->public_method &&
      !connection->authenticated.load()) {
    return fail(RpcError(RpcErrorCode::kUnauthorized,
                         "unauthorized: call hello with the server's token "
                         "first"));
  }

  Responder responder(std::move(id), notification, std::move(done));
  static const json kNoParams = json::object();
  const json& params = params_it == request.end() ? kNoParams : *params_it;
  try {
    entry->handler(params, connection, responder);
  } catch (...) {
    responder.Fail(std::current_exception());
  }
}

void Dispatcher::HandleFrame(std::string_view frame,
                             const std::shared_ptr<ConnectionState>& connection,
                             std::function<void(std::string)> send) {
  if (Blank(frame)) {
    send(std::string());
    return;
  }
  if (TryFastPath(frame, connection, send)) return;
  json value;
  try {
    value = ParseFrame(frame, options_.max_depth);
  } catch (const RpcError& e) {
    send(ErrorLine(e));
    return;
  }

  if (!value.is_array()) {
    Call(value, connection, std::move(send));
    return;
  }

  if (value.empty()) {
    send(ErrorLine(InvalidRequest("empty batch")));
    return;
  }
  if (value.size() > options_.max_batch) {
    send(ErrorLine(InvalidRequest("a batch of " + std::to_string(value.size()) +
                                  " requests is over the limit of " +
                                  std::to_string(options_.max_batch) +
                                  "; split it")));
    return;
  }

  struct Batch {
    std::mutex mutex;
    std::vector<std::string> responses;
    std::size_t remaining = 0;
    std::function<void(std::string)> send;
  };
  auto batch = std::make_shared<Batch>();
  batch->responses.resize(value.size());
  batch->remaining = value.size();
  batch->send = std::move(send);
  for (std::size_t i = 0; i < value.size(); ++i) {
    Call(value[i], connection, [batch, i](std::string response) {
      {
        std::lock_guard lock(batch->mutex);
        batch->responses[i] = std::move(response);
        if (--batch->remaining != 0) return;
      }
      // The last outcome: no other thread touches the batch any more. The
      // responses joined as DumpLine writes an array of them.
      std::string out;
      for (const std::string& r : batch->responses) {
        if (r.empty()) continue;
        out += out.empty() ? '[' : ',';
        out += r;
      }
      if (!out.empty()) out += ']';
      batch->send(std::move(out));
    });
  }
}

}  // namespace sigmad
