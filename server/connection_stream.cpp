#include "connection_stream.h"

namespace sigmad::server {

ConnectionStream::ConnectionStream(Tcp::socket socket, asio::ssl::context* tls)
    : socket_(std::move(socket)) {
  if (tls != nullptr) tls_.emplace(socket_, *tls);
}

asio::awaitable<void> ConnectionStream::Handshake(
    boost::system::error_code& error) {
  error.clear();
  if (!tls_) co_return;
  co_await tls_->async_handshake(
      asio::ssl::stream_base::server,
      asio::redirect_error(asio::use_awaitable, error));
}

asio::awaitable<std::size_t> ConnectionStream::ReadSome(
    asio::mutable_buffer buffer, boost::system::error_code& error) {
  if (tls_) {
    co_return co_await tls_->async_read_some(
        buffer, asio::redirect_error(asio::use_awaitable, error));
  }
  co_return co_await socket_.async_read_some(
      buffer, asio::redirect_error(asio::use_awaitable, error));
}

asio::awaitable<void> ConnectionStream::Write(
    const std::vector<asio::const_buffer>& buffers,
    boost::system::error_code& error) {
  if (tls_) {
    co_await asio::async_write(
        *tls_, buffers, asio::redirect_error(asio::use_awaitable, error));
  } else {
    co_await asio::async_write(
        socket_, buffers, asio::redirect_error(asio::use_awaitable, error));
  }
}

void ConnectionStream::ShutdownSend() {
  boost::system::error_code ignored;
  socket_.shutdown(Tcp::socket::shutdown_send, ignored);
}

void ConnectionStream::ShutdownAndClose() {
  boost::system::error_code ignored;
  socket_.shutdown(Tcp::socket::shutdown_both, ignored);
  socket_.close(ignored);
}

void ConnectionStream::Close() {
  boost::system::error_code ignored;
  socket_.close(ignored);
}

void ConnectionStream::Cancel() {
  boost::system::error_code ignored;
  socket_.cancel(ignored);
}

}  // namespace sigmad::server
