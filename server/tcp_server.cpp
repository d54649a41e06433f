#include "tcp_server.h"

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <system_error>
#include <thread>
#include <vector>

#include "asio.h"  // first: <utility> before Asio
#include "server_tls.h"
#include "sigmad/error.h"
#include "tcp_connection.h"

namespace sigmad::server {
namespace {

using asio::ip::tcp;

// TCP keepalive: first probe after 60 s of silence, then every 10 s, 5
// unanswered probes drop the connection.
constexpr int kKeepaliveIdleS = 60;
constexpr int kKeepaliveIntervalS = 10;
constexpr int kKeepaliveProbes = 5;

// The limits that refuse a connection.
constexpr char kTotal[] = "--max-connections";
constexpr char kPerPeer[] = "--max-connections-per-peer";
// How long a refused TLS peer has to complete the handshake that carries
// the refusal.
constexpr std::chrono::seconds kRefusalHandshake(5);

// host:port, host an IPv4/IPv6 literal or "localhost" (brackets allowed).
tcp::endpoint ParseListen(const std::string& listen) {
  const std::size_t colon = listen.rfind(':');
  if (colon == std::string::npos || colon + 1 == listen.size()) {
    throw InvalidArgumentError("--listen: expected host:port, got \"" + listen +
                               "\"");
  }
  std::string host = listen.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  if (host == "localhost") host = "127.0.0.1";
  const std::string port_text = listen.substr(colon + 1);
  int port = 0;
  for (char c : port_text) {
    if (c < '0' || c > '9' || port > 65535) {
      throw InvalidArgumentError("--listen: bad port \"" + port_text + "\"");
    }
    port = port * 10 + (c - '0');
  }
  if (port > 65535) {
    throw InvalidArgumentError("--listen: bad port \"" + port_text + "\"");
  }
  boost::system::error_code ec;
  const asio::ip::address address = asio::ip::make_address(host, ec);
  if (ec) {
    throw InvalidArgumentError("--listen: \"" + host +
                               "\" is not an IP address");
  }
  return tcp::endpoint(address, static_cast<std::uint16_t>(port));
}

// SO_KEEPALIVE with short probes, so that a peer that vanished without a
// FIN (a crashed host, a dropped NAT entry) is noticed in minutes.
void EnableKeepalive(tcp::socket& socket) {
  boost::system::error_code ec;
  socket.set_option(asio::socket_base::keep_alive(true), ec);
  if (ec) {
    spdlog::debug("SO_KEEPALIVE: {}", ec.message());
    return;
  }
  const int fd = socket.native_handle();
  const auto set = [fd](int option, int value, const char* name) {
    if (::setsockopt(fd, IPPROTO_TCP, option, &value, sizeof value) != 0) {
      spdlog::debug("{}: {}", name,
                    std::error_code(errno, std::system_category()).message());
    }
  };
  set(TCP_KEEPIDLE, kKeepaliveIdleS, "TCP_KEEPIDLE");
  set(TCP_KEEPINTVL, kKeepaliveIntervalS, "TCP_KEEPINTVL");
  set(TCP_KEEPCNT, kKeepaliveProbes, "TCP_KEEPCNT");
}

}  // namespace

struct TcpServer::Impl : std::enable_shared_from_this<TcpServer::Impl> {
  Impl(const TcpServerOptions& o, Dispatcher& d, Service& s,
       std::shared_ptr<ServerTls> t)
      : options(o),
        dispatcher(d),
        service(s),
        tls(std::move(t)),
        acceptor(io),
        signals(io) {}

  TcpServerOptions options;
  Dispatcher& dispatcher;
  Service& service;
  std::shared_ptr<ServerTls> tls;  // null: plain TCP
  asio::io_context io;
  tcp::acceptor acceptor;
  asio::signal_set signals;
  std::uint16_t port = 0;
  std::atomic<bool> stopping{false};
  std::mutex mutex;
  std::map<std::uint64_t, std::weak_ptr<TcpConnection>> connections;
  // Open connections by peer address (for --max-connections-per-peer).
  std::map<asio::ip::address, std::size_t> per_peer;
  std::uint64_t next_connection = 1;
  // Bounds the drain after a stop; cancelled once every connection closed.
  std::shared_ptr<asio::steady_timer> deadline;

  // On the io_context.
  void CancelDeadlineIfDrained() {
    bool open = false;
    {
      std::lock_guard<std::mutex> lock(mutex);
      open = !connections.empty();
    }
    if (!open && deadline) deadline->cancel();
  }

  asio::awaitable<void> Accept() {
    for (;;) {
      boost::system::error_code ec;
      tcp::socket socket = co_await acceptor.async_accept(
          asio::make_strand(io), asio::redirect_error(asio::use_awaitable, ec));
      if (ec) {
        if (stopping || ec == asio::error::operation_aborted) break;
        spdlog::warn("accept failed: {}", ec.message());
        continue;
      }
      boost::system::error_code peer_ec;
      const asio::ip::address address =
          socket.remote_endpoint(peer_ec).address();
      std::uint64_t id = 0;
      const char* refusal = Admit(address, &id);
      if (refusal != nullptr) {
        const auto executor = socket.get_executor();  // the socket's strand
        asio::co_spawn(executor, Refuse(std::move(socket), refusal),
                       asio::detached);
        continue;
      }
      // Replies are small lines: send them at once, not after delayed ACKs.
      socket.set_option(tcp::no_delay(true), ec);
      EnableKeepalive(socket);
      auto strand = asio::make_strand(io);
      auto connection = std::make_shared<TcpConnection>(
          std::move(socket), tls ? &tls->context() : nullptr, strand, id,
          options, dispatcher);
      {
        std::lock_guard<std::mutex> lock(mutex);
        connections[id] = connection;
      }
      service.AttachConnection(id, connection);
      spdlog::info("peer={} conn={} connected", connection->state()->peer, id);
      auto self = shared_from_this();
      const std::string peer = connection->state()->peer;
      connection->Begin([self, id, peer, address] {
        {
          std::lock_guard<std::mutex> lock(self->mutex);
          self->connections.erase(id);
          auto it = self->per_peer.find(address);
          if (it != self->per_peer.end() && --it->second == 0) {
            self->per_peer.erase(it);
          }
        }
        self->service.DetachConnection(id);
        spdlog::info("peer={} conn={} disconnected", peer, id);
        if (self->stopping) {
          asio::post(self->io, [self] { self->CancelDeadlineIfDrained(); });
        }
      });
    }
  }

  // Takes a place for a connection from `address` (its number in *id), or
  // returns which limit refuses it: kTotal or kPerPeer.
  const char* Admit(const asio::ip::address& address, std::uint64_t* id) {
    std::lock_guard<std::mutex> lock(mutex);
    if (connections.size() >= options.max_connections) {
      return kTotal;
    }
    std::size_t& from_peer = per_peer[address];
    if (options.max_connections_per_peer > 0 &&
        from_peer >= options.max_connections_per_peer) {
      if (from_peer == 0) per_peer.erase(address);
      return kPerPeer;
    }
    ++from_peer;
    *id = next_connection++;
    return nullptr;
  }

  asio::awaitable<void> Refuse(tcp::socket socket, const char* limit) {
    std::string message;
    if (limit == kPerPeer) {
      boost::system::error_code ec;
      const std::string peer = socket.remote_endpoint(ec).address().to_string();
      spdlog::warn(
          "refusing a connection from {}: {} open from it "
          "(--max-connections-per-peer)",
          peer, options.max_connections_per_peer);
      message = "too many connections from your address " + peer +
                " (the limit per peer address is " +
                std::to_string(options.max_connections_per_peer) +
                ", the server's --max-connections-per-peer); close some or "
                "retry later";
    } else {
      spdlog::warn("refusing a connection: {} open (--max-connections)",
                   options.max_connections);
      message = "too many connections (the limit is " +
                std::to_string(options.max_connections) + "); retry later";
    }
    const std::string line =
        Dispatcher::ErrorLine(
            RpcError(RpcErrorCode::kLimitExceeded, std::move(message))) +
        "\n";
    // Over TLS the refusal is said inside the session: a peer that does
    // not complete the handshake within kRefusalHandshake is just closed.
    ConnectionStream stream(std::move(socket), tls ? &tls->context() : nullptr);
    asio::steady_timer deadline(stream.socket().get_executor(),
                                kRefusalHandshake);
    deadline.async_wait([&stream](const boost::system::error_code& error) {
      if (!error) stream.Cancel();
    });
    boost::system::error_code ec;
    co_await stream.Handshake(ec);
    const std::vector<asio::const_buffer> buffers{asio::buffer(line)};
    if (!ec) co_await stream.Write(buffers, ec);
    deadline.cancel();
    stream.ShutdownAndClose();
  }

  void StopOnIo() {
    if (stopping.exchange(true)) return;
    spdlog::info("stopping: no new connections, draining the open ones");
    boost::system::error_code ec;
    acceptor.close(ec);
    signals.cancel(ec);
    // A job.wait would outlast the drain: answered now, its reply is among
    // those the connections still write.
    service.BeginDrain();
    // Let replies in flight arrive, then close every connection after its
    // queue is written.
    auto timer = std::make_shared<asio::steady_timer>(io);
    timer->expires_after(std::chrono::milliseconds(200));
    timer->async_wait(
        [self = shared_from_this(), timer](const boost::system::error_code&) {
          std::vector<std::shared_ptr<TcpConnection>> open;
          {
            std::lock_guard<std::mutex> lock(self->mutex);
            for (auto& [id, weak] : self->connections) {
              if (auto c = weak.lock()) open.push_back(c);
            }
          }
          for (auto& c : open) c->Drain(std::chrono::seconds(1));
          // Nothing to drain: do not wait for the deadline.
          if (open.empty() && self->deadline) self->deadline->cancel();
        });
    // A peer that does not read its replies does not hold the exit up.
    deadline = std::make_shared<asio::steady_timer>(io);
    deadline->expires_after(std::chrono::seconds(5));
    deadline->async_wait([this](const boost::system::error_code& ec) {
      if (ec) return;
      bool open = false;
      {
        std::lock_guard<std::mutex> lock(mutex);
        open = !connections.empty();
      }
      if (open) {
        spdlog::warn("connections still open after 5 s: closing them");
        io.stop();
      }
    });
  }
};

std::shared_ptr<ServerTls> LoadServerTls(const TlsFiles& files) {
  return ServerTls::Load(files);
}

std::string DescribeTls(const ServerTls* tls) {
  if (tls == nullptr) return "off";
  return tls->verifies_clients() ? "on, client certificates required" : "on";
}

TcpServer::TcpServer(const TcpServerOptions& options, Dispatcher& dispatcher,
                     Service& service, std::shared_ptr<ServerTls> tls) {
  if (!tls && options.tls.enabled()) tls = ServerTls::Load(options.tls);
  impl_ = std::make_shared<Impl>(options, dispatcher, service, std::move(tls));
}

TcpServer::~TcpServer() { impl_->io.stop(); }

void TcpServer::Start() {
  const tcp::endpoint endpoint = ParseListen(impl_->options.listen);
  boost::system::error_code ec;
  impl_->acceptor.open(endpoint.protocol(), ec);
  if (!ec) impl_->acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) impl_->acceptor.bind(endpoint, ec);
  if (!ec)
    impl_->acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw IoError("cannot listen on " + impl_->options.listen + ": " +
                  ec.message());
  }
  impl_->port = impl_->acceptor.local_endpoint().port();
  if (!impl_->options.port_file.empty()) {
    const std::string tmp = impl_->options.port_file + ".tmp";
    {
      std::ofstream out(tmp, std::ios::trunc);
      out << impl_->port << "\n";
      if (!out) throw IoError("cannot write the port file " + tmp);
    }
    if (std::rename(tmp.c_str(), impl_->options.port_file.c_str()) != 0) {
      throw IoError("cannot write the port file " + impl_->options.port_file);
    }
  }
  spdlog::info("listening on {}:{}{}", endpoint.address().to_string(),
               impl_->port,
               !impl_->tls                      ? ""
               : impl_->tls->verifies_clients() ? " (TLS, client certificates "
                                                  "required)"
                                                : " (TLS)");
  if (impl_->options.handle_signals) {
    impl_->signals.add(SIGTERM);
    impl_->signals.add(SIGINT);
    impl_->signals.async_wait(
        [impl = impl_](const boost::system::error_code& error, int signal) {
          if (error) return;
          spdlog::info("signal {}: shutting down", signal);
          impl->StopOnIo();
        });
  }
  impl_->service.SetShutdownHandler([weak = std::weak_ptr<Impl>(impl_)] {
    if (auto impl = weak.lock()) {
      asio::post(impl->io, [impl] { impl->StopOnIo(); });
    }
  });
  asio::co_spawn(impl_->io, impl_->Accept(), asio::detached);
}

std::uint16_t TcpServer::port() const { return impl_->port; }

void TcpServer::Run() {
  const int n = std::max(1, impl_->options.io_threads);
  std::vector<std::thread> threads;
  for (int i = 1; i < n; ++i) {
    threads.emplace_back([this] { impl_->io.run(); });
  }
  impl_->io.run();
  for (std::thread& t : threads) t.join();
  impl_->service.SetShutdownHandler({});
}

void TcpServer::Stop() {
  asio::post(impl_->io, [impl = impl_] { impl->StopOnIo(); });
}

}  // namespace sigmad::server
