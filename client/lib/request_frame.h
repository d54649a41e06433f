// One request line of the protocol (proto-json/PROTOCOL.md), written into a
// buffer that is reused, so that sending allocates nothing once it has
// grown; the last method name is kept with its quotes and escapes.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace sigmad::client {

class RequestFrame {
 public:
  // {"jsonrpc":"2.0","id":id,"method":method,"params":params_json}\n, valid
  // until the next call. `params_json` is written as it is.
  const std::string& Build(std::uint64_t id, const std::string& method,
                           std::string_view params_json);

 private:
  std::string text_;
  std::string method_;
  std::string quoted_method_;
};

}  // namespace sigmad::client
