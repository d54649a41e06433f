#include "lib/address.h"

#include <charconv>

#include "sigmad/error.h"

namespace sigmad::client {
namespace {

[[noreturn]] void Fail(const std::string& text, const std::string& why) {
  throw InvalidArgumentError("invalid address '" + text + "': " + why +
                             " (expected host:port, e.g. " + kDefaultAddress +
                             ")");
}

}  // namespace

std::string Address::ToString() const {
  const bool v6 = host.find(':') != std::string::npos;
  return (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

Address ParseAddress(const std::string& text) {
  Address address;
  std::string port_text;
  if (!text.empty() && text.front() == '[') {
    const std::size_t close = text.find(']');
    if (close == std::string::npos) Fail(text, "missing ']'");
    address.host = text.substr(1, close - 1);
    if (close + 1 >= text.size() || text[close + 1] != ':') {
      Fail(text, "missing ':port' after ']'");
    }
    port_text = text.substr(close + 2);
  } else {
    const std::size_t colon = text.rfind(':');
    if (colon == std::string::npos) Fail(text, "missing ':port'");
    address.host = text.substr(0, colon);
    if (address.host.find(':') != std::string::npos) {
      Fail(text, "write IPv6 hosts in brackets, e.g. [::1]:7474");
    }
    port_text = text.substr(colon + 1);
  }
  if (address.host.empty()) address.host = "127.0.0.1";
  if (port_text.empty()) Fail(text, "missing port");
  unsigned port = 0;
  const char* end = port_text.data() + port_text.size();
  const auto [ptr, ec] = std::from_chars(port_text.data(), end, port);
  if (ec != std::errc() || ptr != end) Fail(text, "the port is not a number");
  if (port < 1 || port > 65535) Fail(text, "the port must be in 1..65535");
  address.port = static_cast<std::uint16_t>(port);
  return address;
}

}  // namespace sigmad::client
