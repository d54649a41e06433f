// The one way into Asio: Boost 1.74's asio/awaitable.hpp uses std::exchange
// without including <utility>, so <utility> comes first (DESIGN.md §1).
#pragma once

// clang-format off
#include <utility>

#include <boost/asio.hpp>
#include <boost/asio/awaitable.hpp>
#include <boost/asio/co_spawn.hpp>
#include <boost/asio/detached.hpp>
#include <boost/asio/use_awaitable.hpp>
// clang-format on

namespace sigmad::server {
namespace asio = boost::asio;
}  // namespace sigmad::server
