// The reading half of a client's connection (client.h), without the
// socket: the bytes read, cut into lines, each line a response (kept in the
// RequestTable for its request), a notification (to the handler) or a batch
// of them.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "lib/client.h"
#include "lib/request_table.h"

namespace sigmad::client {

// Why the connection must close after a line: the server broke the protocol
// (`violation` says how: a transport failure), or it sent an error about no
// request in particular (`error`, to throw as it is).
struct ReadStop {
  std::string violation;  // when there is no `error`
  std::optional<ClientError> error;
};

class ResponseReader {
 public:
  void OnNotification(Client::NotificationHandler handler) {
    handler_ = std::move(handler);
  }
  // Client::set_skip_results.
  void set_skip_results(bool skip) { skip_results_ = skip; }

  // Bytes read from the connection.
  void Append(const char* data, std::size_t size) { input_.append(data, size); }

  // Handles the whole lines read so far: a response to a request of `table`
  // in flight is kept there, one to no such request dropped; notifications
  // go to the handler, each counted in *notifications. A partial line waits
  // for more bytes. On a stop, the lines after it are not handled.
  std::optional<ReadStop> HandleLines(RequestTable& table, int* notifications);

  // Drops the bytes not handled (the connection closed).
  void Clear() { input_.clear(); }

 private:
  std::optional<ReadStop> HandleMessage(nlohmann::json& m, RequestTable& table,
                                        int* notifications);
  bool KeepWithoutResult(std::string_view line, RequestTable& table);

  std::string input_;  // bytes read, not yet a whole line
  Client::NotificationHandler handler_;
  bool skip_results_ = false;
};

}  // namespace sigmad::client
