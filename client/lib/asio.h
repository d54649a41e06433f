// The one header through which the client includes Boost.Asio. Boost 1.74's
// boost/asio/awaitable.hpp uses std::exchange without including <utility>,
// so <utility> comes first (DESIGN.md §1). Include only this, never an Asio
// header directly.
#pragma once

// clang-format off
#include <utility>

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/asio/write.hpp>
// clang-format on
