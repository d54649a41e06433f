// "host:port" addresses of a sigmad daemon.
#pragma once

#include <cstdint>
#include <string>

namespace sigmad::client {

inline constexpr const char* kDefaultAddress = "127.0.0.1:7474";

struct Address {
  std::string host;
  std::uint16_t port = 0;

  // "host:port", with IPv6 hosts in brackets ("[::1]:7474").
  std::string ToString() const;
};

// Parses "host:port", "[v6]:port" or ":port" (host 127.0.0.1). The port is
// 1..65535. Throws InvalidArgumentError saying what to write instead.
Address ParseAddress(const std::string& text);

}  // namespace sigmad::client
