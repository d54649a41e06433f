#include "lib/response_reader.h"

#include <cstdint>
#include <utility>

#include "lib/reply_scan.h"

namespace sigmad::client {
namespace {

using nlohmann::json;

// A line longer than this is not a frame the protocol allows.
constexpr std::size_t kMaxFrameBytes = 64u << 20;

ClientError ErrorOf(const json& e) {
  const int code = e.contains("code") && e["code"].is_number_integer()
                       ? e["code"].get<int>()
                       : -32603;
  std::string message = e.contains("message") && e["message"].is_string()
                            ? e["message"].get<std::string>()
                            : std::string("error without a message");
  return ClientError(code, message, e.contains("data") ? e["data"] : json());
}

ReadStop Violation(std::string what) { return ReadStop{std::move(what), {}}; }

}  // namespace

std::optional<ReadStop> ResponseReader::HandleLines(RequestTable& table,
                                                    int* notifications) {
  std::size_t begin = 0;
  for (;;) {
    const std::size_t end = input_.find('\n', begin);
    if (end == std::string::npos) break;
    const std::string_view line(input_.data() + begin, end - begin);
    begin = end + 1;
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    if (skip_results_ && KeepWithoutResult(line, table)) continue;
    json message = json::parse(line, nullptr, false);
    if (message.is_discarded()) {
      return Violation("the server sent a line that is not JSON");
    }
    if (message.is_array()) {
      for (json& m : message) {
        if (auto stop = HandleMessage(m, table, notifications)) return stop;
      }
    } else if (auto stop = HandleMessage(message, table, notifications)) {
      return stop;
    }
  }
  input_.erase(0, begin);
  if (input_.size() > kMaxFrameBytes) {
    return Violation("the server sent a line over " +
                     std::to_string(kMaxFrameBytes >> 20) + " MiB");
  }
  return std::nullopt;
}

std::optional<ReadStop> ResponseReader::HandleMessage(json& m,
                                                      RequestTable& table,
                                                      int* notifications) {
  if (!m.is_object()) {
    return Violation("the server sent a message that is not an object");
  }
  const auto id = m.find("id");
  const bool has_id = id != m.end() && !id->is_null();
  if (m.contains("method") && !has_id) {
    ++*notifications;
    if (handler_) {
      handler_(m["method"].is_string() ? m["method"].get<std::string>() : "",
               m.contains("params") ? m["params"] : json::object());
    }
    return std::nullopt;
  }
  if (!has_id) {
    // An error about no request in particular (a frame it could not
    // parse, a limit): the server closes the connection after it.
    return ReadStop{
        {},
        m.contains("error")
            ? ErrorOf(m["error"])
            : ClientError::Transport("the server sent a response without id")};
  }
  if (!id->is_number_unsigned()) return std::nullopt;  // not ours
  Response response;
  response.id = id->get<std::uint64_t>();
  if (!table.InFlight(response.id)) return std::nullopt;
  if (m.contains("error")) {
    response.error = ErrorOf(m["error"]);
  } else {
    response.result = std::move(m["result"]);
  }
  table.Keep(std::move(response));
  return std::nullopt;
}

// With skip_results_: takes a line that is plainly a result of ours (or of
// no request of ours) from its id alone. False when it needs the parser.
bool ResponseReader::KeepWithoutResult(std::string_view line,
                                       RequestTable& table) {
  const std::optional<ReplyShape> shape = ScanReply(line);
  if (!shape || !shape->id || !shape->has_result || shape->has_error ||
      shape->has_method) {
    return false;
  }
  Response response;
  response.id = *shape->id;
  if (table.InFlight(response.id)) table.Keep(std::move(response));
  return true;
}

}  // namespace sigmad::client
