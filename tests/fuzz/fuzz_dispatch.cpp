// libFuzzer target: one input is the byte stream of one connection. It goes
// the way server/tcp_connection.cpp sends a connection's bytes: LineFramer cuts
// it into frames, blank frames are skipped, every other frame goes to
// Dispatcher::HandleFrame with the real Service registered, and the replies
// come back through the frame's send callback, possibly later and from the
// compute or job threads. The input's first byte 'T' (dropped) selects a
// daemon with a token (hello required first).
//
// Aborts (a bug found) when:
//  - a reply or notification line is not one JSON-RPC 2.0 line: not valid
//    JSON, a '\n' inside, a reply without "jsonrpc":"2.0", a valid id and
//    exactly one of result and error, an error without an integer code of
//    PROTOCOL.md's table and a message, an array reply to a non-batch frame;
//  - a frame is answered twice (an exception escaping HandleFrame is
//    answered as the transport does, with ToRpcError's response);
//  - an error is -32603 internal (the server threw something it did not
//    mean to: "a bug" in PROTOCOL.md), unless the daemon is being stopped by
//    the harness (then pending calls are dropped with -32603 on purpose) or
//    SIGMAD_FUZZ_ALLOW_INTERNAL lets it pass (see InternalErrorAllowed);
//  - the lines of the input cut in one piece differ from those cut in small
//    chunks (the transport reads arbitrary pieces);
//  - a frame's send callback is still held once the service has stopped.
// ASan, UBSan and LeakSanitizer catch the rest.
//
// Every input ends with every reply in: the harness waits up to kGrace for
// them. A daemon whose state the input changed (a session or a job was
// made), or that still owes replies then (job.wait on a running job, a long
// computation), is stopped and destroyed before the input returns: Stop()
// cancels the jobs, waits for the threads and drops what is still pending.
// So a job never outlives its input, and every input starts on a fresh
// daemon ("s-1" and "j-1" are the first ids again), which keeps runs
// reproducible.
#include <spdlog/logger.h>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iterator>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#ifndef SIGMAD_FUZZ_PARSE_ONLY
#include "service.h"
#endif
#include "sigmad/proto/dispatcher.h"
#include "sigmad/proto/framing.h"
#include "sigmad/proto/messages.h"
#include "sigmad/proto/rpc_error.h"

namespace {

using nlohmann::json;
using sigmad::Dispatcher;
using sigmad::RpcError;
using sigmad::RpcErrorCode;

// Small limits, so that the fuzzer reaches them with small inputs.
constexpr std::size_t kMaxFrameBytes = 4096;
constexpr std::size_t kMaxBatch = 64;
[[maybe_unused]] constexpr std::size_t kMaxSessions = 4;
constexpr char kToken[] = "fuzz-token";
constexpr char kTokenMarker = 'T';
// How long an input may wait for its replies before the daemon is stopped.
constexpr std::chrono::milliseconds kGrace(50);
// The pieces the byte stream is fed in, in turn, for the framing check.
constexpr std::size_t kChunks[] = {1, 3, 8, 61, 509, 4096};

[[noreturn]] void Die(const char* what, std::string_view line) {
  constexpr std::size_t kShown = 4000;
  std::fprintf(stderr, "fuzz_dispatch: %s\n  line (%zu bytes): %.*s\n", what,
               line.size(), static_cast<int>(std::min(line.size(), kShown)),
               line.data());
  std::abort();
}

// SIGMAD_FUZZ_TRACE=1: every line the daemon gets and sends goes to stderr
// (to see what an input does: fuzz_dispatch INPUT).
void Trace(std::string_view what, std::string_view line) {
  static const bool trace = [] {
    const char* value = std::getenv("SIGMAD_FUZZ_TRACE");
    return value != nullptr && std::string_view(value) == "1";
  }();
  if (!trace) return;
  std::fprintf(stderr, "%.*s %.*s\n", static_cast<int>(what.size()),
               what.data(), static_cast<int>(line.size()), line.data());
}

// SIGMAD_FUZZ_ALLOW_INTERNAL: "1" lets every -32603 pass, another value
// those whose line contains it (to fuzz on past a known bug).
bool InternalErrorAllowed(std::string_view line) {
  static const std::string allowed = [] {
    const char* value = std::getenv("SIGMAD_FUZZ_ALLOW_INTERNAL");
    return std::string(value == nullptr ? "" : value);
  }();
  if (allowed.empty()) return false;
  return allowed == "1" || line.find(allowed) != std::string_view::npos;
}

bool KnownErrorCode(std::int64_t code) {
  constexpr RpcErrorCode kCodes[] = {
      RpcErrorCode::kParseError,     RpcErrorCode::kInvalidRequest,
      RpcErrorCode::kMethodNotFound, RpcErrorCode::kInvalidParams,
      RpcErrorCode::kInternalError,  RpcErrorCode::kUnknownSession,
      RpcErrorCode::kUnknownJob,     RpcErrorCode::kUnauthorized,
      RpcErrorCode::kLimitExceeded,  RpcErrorCode::kBusy,
      RpcErrorCode::kJobNotFinished, RpcErrorCode::kIndeterminate,
  };
  return std::any_of(std::begin(kCodes), std::end(kCodes),
                     [code](RpcErrorCode known) {
                       return static_cast<std::int64_t>(known) == code;
                     });
}

bool Blank(std::string_view frame) {
  return frame.find_first_not_of(" \t\r") == std::string_view::npos;
}

// What the replies of one input tell: frames still owed a reply, and
// whether the daemon's state changed.
class Tracker {
 public:
  void Open() {
    std::lock_guard<std::mutex> lock(mutex_);
    ++open_;
  }
  void Close() {
    std::lock_guard<std::mutex> lock(mutex_);
    --open_;
    if (open_ == 0) idle_.notify_all();
  }
  // True once no frame is open, false after `timeout`.
  bool WaitIdle(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return idle_.wait_for(lock, timeout, [this] { return open_ == 0; });
  }

  std::atomic<bool> dirty{false};  // a session or a job exists
  // A frame that may have made one without a reply showing it: a
  // notification, or a batch (some of its requests may be notifications).
  std::atomic<bool> unseen{false};
  std::atomic<bool> stopping{false};  // the harness is stopping the daemon

 private:
  std::mutex mutex_;
  std::condition_variable idle_;
  int open_ = 0;
};

void CheckError(const json& error, std::string_view line,
                const Tracker& tracker) {
  if (!error.is_object()) Die("\"error\" is not an object", line);
  for (const auto& [key, value] : error.items()) {
    if (key != "code" && key != "message" && key != "data") {
      Die("unknown member in an error object", line);
    }
  }
  const auto code = error.find("code");
  if (code == error.end() || !code->is_number_integer()) {
    Die("an error without an integer code", line);
  }
  if (!KnownErrorCode(code->get<std::int64_t>())) {
    Die("an error code not in PROTOCOL.md", line);
  }
  const auto message = error.find("message");
  if (message == error.end() || !message->is_string() ||
      message->get_ref<const std::string&>().empty()) {
    Die("an error without a message", line);
  }
  if (code->get<std::int64_t>() ==
          static_cast<std::int64_t>(RpcErrorCode::kInternalError) &&
      !tracker.stopping.load() && !InternalErrorAllowed(line)) {
    Die("-32603 internal error (SIGMAD_FUZZ_ALLOW_INTERNAL lets it pass)",
        line);
  }
}

void CheckResponse(const json& response, std::string_view line,
                   Tracker& tracker) {
  if (!response.is_object()) Die("a response is not an object", line);
  for (const auto& [key, value] : response.items()) {
    if (key != "jsonrpc" && key != "id" && key != "result" && key != "error") {
      Die("unknown member in a response", line);
    }
  }
  const auto version = response.find("jsonrpc");
  if (version == response.end() || *version != "2.0") {
    Die("a response without \"jsonrpc\":\"2.0\"", line);
  }
  const auto id = response.find("id");
  if (id == response.end() ||
      !(id->is_string() || id->is_number() || id->is_null())) {
    Die("a response without a valid id", line);
  }
  const auto result = response.find("result");
  const auto error = response.find("error");
  if ((result == response.end()) == (error == response.end())) {
    Die("a response needs exactly one of result and error", line);
  }
  if (error != response.end()) {
    CheckError(*error, line, tracker);
    return;
  }
  // session.create and learn.start answer {"session"...} and {"job"};
  // other results with those members need one to exist already.
  if (result->is_object() &&
      (result->contains("session") || result->contains("job"))) {
    tracker.dirty = true;
  }
}

json ParseLine(std::string_view line) {
  if (line.find('\n') != std::string_view::npos) Die("a '\\n' in a line", line);
  json value = json::parse(line, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded()) Die("a line that is not JSON", line);
  return value;
}

// A reply line to one frame.
void CheckReplyLine(std::string_view line, bool batch_frame, Tracker& tracker) {
  Trace("<-", line);
  const json reply = ParseLine(line);
  if (!reply.is_array()) {
    CheckResponse(reply, line, tracker);
    // A batch frame gets one object only when it is refused as a whole.
    if (batch_frame && (!reply.contains("error") || !reply["id"].is_null())) {
      Die("a batch answered by one response that is not an error with id "
          "null",
          line);
    }
    return;
  }
  if (!batch_frame) Die("an array reply to a frame that is no batch", line);
  if (reply.empty()) Die("an empty batch reply", line);
  for (const json& response : reply) CheckResponse(response, line, tracker);
}

// job.progress and job.done, sent to a connection that subscribed.
void CheckNotificationLine(std::string_view line) {
  Trace("<~", line);
  const json message = ParseLine(line);
  if (!message.is_object()) Die("a notification is not an object", line);
  for (const auto& [key, value] : message.items()) {
    if (key != "jsonrpc" && key != "method" && key != "params") {
      Die("unknown member in a notification", line);
    }
  }
  if (message.value("jsonrpc", json()) != "2.0") {
    Die("a notification without \"jsonrpc\":\"2.0\"", line);
  }
  const json method = message.value("method", json());
  if (method != "job.progress" && method != "job.done") {
    Die("a notification of an unknown method", line);
  }
  if (!message.value("params", json()).is_object()) {
    Die("a notification without params", line);
  }
}

// Held by the send callback of one frame: the frame is closed when the
// dispatcher and the service have let go of every copy of the callback.
class FrameTicket {
 public:
  FrameTicket(std::shared_ptr<Tracker> tracker, bool batch)
      : tracker_(std::move(tracker)), batch_(batch) {
    tracker_->Open();
  }
  ~FrameTicket() {
    if (replies_.load() == 0) {
      Die("a frame's callback was dropped without an outcome", "");
    }
    if (batch_ || !answered_) tracker_->unseen = true;
    tracker_->Close();
  }
  FrameTicket(const FrameTicket&) = delete;
  FrameTicket& operator=(const FrameTicket&) = delete;

  // Every frame is finished by exactly one call: its reply, or the empty
  // line of a frame that owes none.
  void OnReply(const std::string& line) {
    if (replies_.fetch_add(1) != 0) Die("a second reply to one frame", line);
    if (line.empty()) {
      answered_ = false;
      return;
    }
    CheckReplyLine(line, batch_, *tracker_);
  }

 private:
  std::shared_ptr<Tracker> tracker_;
  const bool batch_;
  std::atomic<int> replies_{0};
  bool answered_ = true;  // written by the one outcome, read after it
};

#ifdef SIGMAD_FUZZ_PARSE_ONLY
class CheckingSink {  // nothing sends notifications without a service
 public:
  void SendLine(std::string line) { CheckNotificationLine(line); }
};
#else
class CheckingSink : public sigmad::server::NotificationSink {
 public:
  void SendLine(std::string line) override { CheckNotificationLine(line); }
};
#endif

#ifdef SIGMAD_FUZZ_PARSE_ONLY
// fuzz_parse: the dispatcher with the protocol's own parameter parsers as
// its handlers (sigmad/proto/messages.h), answered at once: no service, no
// threads, no state, many times faster than fuzz_dispatch, for the part of
// the path that hostile input meets first.
constexpr bool kParseOnly = true;

struct Daemon {
  explicit Daemon(bool token) : dispatcher(DispatcherOptionsFor(token)) {
    auto add = [this](const char* method, auto parse, bool public_method) {
      dispatcher.Register(
          method,
          [parse](const json& params,
                  const std::shared_ptr<sigmad::ConnectionState>&,
                  sigmad::Responder r) {
            parse(params);
            r.Result({{"parsed", true}});
          },
          public_method);
    };
    dispatcher.Register(
        "hello",
        [token](const json& params,
                const std::shared_ptr<sigmad::ConnectionState>& connection,
                sigmad::Responder r) {
          const sigmad::HelloParams hello = sigmad::ParseHelloParams(params);
          if (token && hello.token != std::optional<std::string>(kToken)) {
            throw RpcError(RpcErrorCode::kUnauthorized, "wrong token");
          }
          connection->authenticated = true;
          r.Result({{"server", "sigmad"}});
        },
        true);
    using namespace sigmad;  // the Parse*Params functions
    add("session.create", ParseSessionCreateParams, false);
    // A session's space picks its parser: every input goes through the se3
    // one (its errors dropped) and then the se2 one, which answers.
    const auto both_spaces = [](auto parse) {
      return [parse](const json& params) {
        try {
          parse(params, Space::kSe3);
        } catch (const std::exception&) {
        }
        return parse(params, Space::kSe2);
      };
    };
    add("session.update", both_spaces(ParseSessionUpdateParams), false);
    add("session.estimate", ParseSessionEstimateParams, false);
    add("session.marginal", ParseSessionMarginalParams, false);
    add("session.info", ParseSessionParams, false);
    add("session.list", ParseSessionListParams, false);
    add("session.set_model", both_spaces(ParseSessionSetModelParams), false);
    add("session.close", ParseSessionParams, false);
    add("learn.gradient", ParseLearnGradientParams, false);
    add("learn.start", ParseLearnStartParams, false);
    for (const char* method :
         {"job.get", "job.wait", "job.cancel", "job.resume", "job.subscribe"}) {
      add(method, ParseJobParams, false);
    }
    add("job.list", ParseEmptyParams, false);
    add("model.get", ParseModelGetParams, false);
    add("server.stats", ParseEmptyParams, false);
    add("server.shutdown", ParseEmptyParams, false);
  }
  static sigmad::DispatcherOptions DispatcherOptionsFor(bool token) {
    sigmad::DispatcherOptions o;
    o.max_batch = kMaxBatch;
    o.require_hello = token;
    return o;
  }
  void Attach(std::uint64_t, const std::shared_ptr<CheckingSink>&) {}
  void Detach(std::uint64_t) {}

  Dispatcher dispatcher;
};
#else
constexpr bool kParseOnly = false;

// One daemon: its dispatcher and service, as server/main.cpp wires them.
struct Daemon {
  explicit Daemon(bool token)
      : dispatcher(DispatcherOptionsFor(token)),
        service(ServiceOptionsFor(token)) {
    service.Register(dispatcher);
  }

  static sigmad::DispatcherOptions DispatcherOptionsFor(bool token) {
    sigmad::DispatcherOptions o;
    o.max_batch = kMaxBatch;
    o.require_hello = token;
    return o;
  }
  static sigmad::server::ServiceOptions ServiceOptionsFor(bool token) {
    sigmad::server::ServiceOptions o;
    o.compute_threads = 1;
    o.job_threads = 1;
    o.max_sessions = kMaxSessions;
    if (token) o.token = kToken;
    o.max_frame_bytes = kMaxFrameBytes;
    o.max_batch = kMaxBatch;
    return o;
  }

  void Attach(std::uint64_t id, const std::shared_ptr<CheckingSink>& sink) {
    service.AttachConnection(id, sink);
  }
  void Detach(std::uint64_t id) { service.DetachConnection(id); }

  // Declared first: the service (its handlers) must go first.
  Dispatcher dispatcher;
  sigmad::server::Service service;
};
#endif

struct Harness {
  std::unique_ptr<Daemon> daemons[2];  // without, with a token
  std::uint64_t next_connection = 1;
};

Harness* harness = nullptr;

// The lines of `input` as the transport gets them. Aborts when cutting it
// in one piece and in small chunks disagree.
std::vector<std::string> CutFrames(std::string_view input, bool* overflowed) {
  sigmad::LineFramer whole(kMaxFrameBytes);
  std::vector<std::string> frames;
  const bool whole_ok = whole.Feed(input, &frames);

  sigmad::LineFramer chunked(kMaxFrameBytes);
  std::vector<std::string> chunk_frames;
  bool chunked_ok = true;
  std::size_t at = 0;
  for (std::size_t i = 0; chunked_ok && at < input.size(); ++i) {
    const std::size_t n =
        std::min(kChunks[i % std::size(kChunks)], input.size() - at);
    chunked_ok = chunked.Feed(input.substr(at, n), &chunk_frames);
    at += n;
  }
  if (whole_ok != chunked_ok || frames != chunk_frames ||
      whole.buffered() != chunked.buffered()) {
    Die("LineFramer cuts the input differently when fed in chunks", input);
  }
  *overflowed = !whole_ok;
  return frames;
}

// Whether the daemon holds sessions or jobs, also those made by requests
// that were not answered. server.stats answers at once; if it did not, or
// not as expected, the answer is yes.
bool HoldsState(Daemon& daemon, const std::shared_ptr<Tracker>& tracker) {
  auto admin = std::make_shared<sigmad::ConnectionState>();
  admin->id = harness->next_connection++;
  admin->peer = "fuzz-harness";
  admin->authenticated = true;
  auto holds = std::make_shared<std::atomic<bool>>(true);
  daemon.dispatcher.HandleFrame(
      R"({"jsonrpc":"2.0","id":0,"method":"server.stats"})", admin,
      [holds, tracker](const std::string& line) {
        CheckReplyLine(line, false, *tracker);
        const json stats = json::parse(line).at("result");
        bool any = stats.at("sessions") != 0;
        for (const auto& [state, count] : stats.at("jobs").items()) {
          any = any || count != 0;
        }
        *holds = any;
      });
  return holds->load();
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  // Log lines are formatted (that code runs too) but go nowhere.
  auto logger = std::make_shared<spdlog::logger>(
      "fuzz", std::make_shared<spdlog::sinks::null_sink_mt>());
  logger->set_level(spdlog::level::trace);
  spdlog::set_default_logger(std::move(logger));
  harness = new Harness;
  // Registered after LeakSanitizer's own hook, so it runs before the leak
  // check at exit: the daemons' threads are joined and their memory freed,
  // and whatever is left is a real leak.
  std::atexit([] {
    delete harness;
    harness = nullptr;
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  std::string_view input(reinterpret_cast<const char*>(data), size);
  const bool token = !input.empty() && input.front() == kTokenMarker;
  if (token) input.remove_prefix(1);
  std::unique_ptr<Daemon>& daemon = harness->daemons[token ? 1 : 0];
  if (!daemon) daemon = std::make_unique<Daemon>(token);

  bool overflowed = false;
  const std::vector<std::string> frames = CutFrames(input, &overflowed);

  auto tracker = std::make_shared<Tracker>();
  auto sink = std::make_shared<CheckingSink>();
  auto connection = std::make_shared<sigmad::ConnectionState>();
  connection->id = harness->next_connection++;
  connection->peer = "fuzz";
  daemon->Attach(connection->id, sink);
  for (const std::string& frame : frames) {
    if (Blank(frame)) continue;  // as the transport does
    Trace("->", frame);
    const bool batch = frame[frame.find_first_not_of(" \t\r")] == '[';
    auto ticket = std::make_shared<FrameTicket>(tracker, batch);
    try {
      daemon->dispatcher.HandleFrame(
          frame, connection,
          [ticket](const std::string& line) { ticket->OnReply(line); });
    } catch (const std::exception& e) {
      // The transport answers such a frame with the exception as an error:
      // -32603 unless it is an RpcError, which the check then reports.
      ticket->OnReply(Dispatcher::ErrorLine(sigmad::ToRpcError(e)));
    }
  }
  if (overflowed) {
    // The transport's own reply before it closes the connection.
    CheckReplyLine(Dispatcher::ErrorLine(RpcError(RpcErrorCode::kLimitExceeded,
                                                  "frame over the limit")),
                   false, *tracker);
  }

  const bool idle = tracker->WaitIdle(kGrace);
  daemon->Detach(connection->id);
  if (kParseOnly) {
    // Every frame is answered at once, and there is no state to drop.
    if (!idle) Die("a frame was not answered", input);
    return 0;
  }
  if (!idle || tracker->dirty ||
      (tracker->unseen && HoldsState(*daemon, tracker))) {
    tracker->stopping = true;
    daemon.reset();
    if (!tracker->WaitIdle(std::chrono::milliseconds(0))) {
      Die("a frame's send callback outlived the service", input);
    }
  }
  return 0;
}
