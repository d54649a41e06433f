// The client library without a daemon: addresses, the wire forms, and the
// Client against a scripted loopback peer (plain POSIX sockets).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "lib/address.h"
#include "lib/client.h"
#include "lib/wire.h"
#include "sigmad/error.h"

namespace sigmad::client {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

TEST(ParseAddressTest, HostAndPort) {
  const Address a = ParseAddress("127.0.0.1:7474");
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, 7474);
  EXPECT_EQ(a.ToString(), "127.0.0.1:7474");
  EXPECT_EQ(ParseAddress("localhost:1").host, "localhost");
  EXPECT_EQ(ParseAddress("localhost:65535").port, 65535);
}

TEST(ParseAddressTest, Ipv6InBracketsAndEmptyHost) {
  const Address a = ParseAddress("[::1]:80");
  EXPECT_EQ(a.host, "::1");
  EXPECT_EQ(a.port, 80);
  EXPECT_EQ(a.ToString(), "[::1]:80");
  EXPECT_EQ(ParseAddress(":9000").host, "127.0.0.1");
}

TEST(ParseAddressTest, RejectsMalformed) {
  for (const char* bad :
       {"", "localhost", "host:", "host:0", "host:65536", "host:12x", "host:-1",
        "::1:80", "[::1]80", "[::1", "host:99999999999"}) {
    EXPECT_THROW(ParseAddress(bad), InvalidArgumentError) << bad;
  }
  try {
    ParseAddress("localhost");
    FAIL();
  } catch (const InvalidArgumentError& e) {
    EXPECT_NE(std::string(e.what()).find("host:port"), std::string::npos);
  }
}

TEST(WireTest, FactorsCarrySigmasOnlyWhenTheyDifferFromTheModel) {
  ObservationModel model;
  model.Set(FactorType::kOdom, DiagonalNoise(Eigen::Vector3d(0.1, 0.1, 0.1)));
  const Factor odom = Factor::Odom(
      2, 3, SE2(1, 0, 0.5), DiagonalNoise(Eigen::Vector3d(0.1, 0.1, 0.1)));
  const json j = FactorToWire(odom, model);
  EXPECT_EQ(j["type"], "odom");
  EXPECT_EQ(j["keys"], json({2, 3}));
  EXPECT_EQ(j["z"], json({1.0, 0.0, 0.5}));
  EXPECT_FALSE(j.contains("sigmas"));
  const Factor prior =
      Factor::Prior(0, SE2(), DiagonalNoise(Eigen::Vector3d(0.01, 0.01, 0.01)));
  const json p = FactorToWire(prior, model);
  EXPECT_EQ(p["keys"], json({0}));
  EXPECT_EQ(p["sigmas"], json({0.01, 0.01, 0.01}));
  const Factor xy =
      Factor::GpsXy(4, Vector2(1, 2), DiagonalNoise(Eigen::Vector2d(1, 2)));
  EXPECT_EQ(FactorToWire(xy, model)["z"], json({1.0, 2.0}));
  // A range names its beacon and carries its scalar reading, as the daemon
  // reads it (the one codec of proto-json).
  model.Set(FactorType::kRange, DiagonalNoise::Isotropic(1, 1.2));
  const Factor range = Factor::Range(7, 5, Vector2(1, 2), 12.5,
                                     DiagonalNoise::Isotropic(1, 1.2));
  EXPECT_EQ(FactorToWire(range, model),
            json::parse(R"({"type":"range","keys":[7],"beacon":5,"z":12.5})"));
}

TEST(WireTest, SplitListAndOnesModel) {
  EXPECT_EQ(SplitList("a,,b,"), (std::vector<std::string>{"a", "b"}));
  EXPECT_TRUE(SplitList("").empty());
  EXPECT_EQ(OnesModel({"odom", "gps_xy"}),
            json({{"odom", {1.0, 1.0, 1.0}}, {"gps_xy", {1.0, 1.0}}}));
}

// A peer on 127.0.0.1 that accepts one connection and runs a script.
class Peer {
 public:
  using Script = std::function<void(Peer&)>;

  // Serves `connections` connections one after the other.
  explicit Peer(Script script, int connections = 1) {
    listener_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;
    EXPECT_EQ(
        ::bind(listener_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
    EXPECT_EQ(::listen(listener_, 4), 0);
    socklen_t len = sizeof(addr);
    ::getsockname(listener_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    thread_ = std::thread([this, script, connections] {
      for (int i = 0; i < connections; ++i) {
        fd_ = ::accept(listener_, nullptr, nullptr);
        if (fd_ < 0) return;
        buffer_.clear();
        script(*this);
        if (fd_ >= 0) Close();
      }
    });
  }
  ~Peer() {
    thread_.join();
    if (fd_ >= 0) ::close(fd_);
    ::close(listener_);
  }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }

  json ReadRequest() {
    for (;;) {
      const std::size_t end = buffer_.find('\n');
      if (end != std::string::npos) {
        const std::string line = buffer_.substr(0, end);
        buffer_.erase(0, end + 1);
        return json::parse(line);
      }
      char chunk[4096];
      const ssize_t n = ::read(fd_, chunk, sizeof(chunk));
      if (n <= 0) return nullptr;
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }
  void Write(const json& message) {
    const std::string line = message.dump() + "\n";
    EXPECT_EQ(::write(fd_, line.data(), line.size()),
              static_cast<ssize_t>(line.size()));
  }
  void Close() {
    ::close(fd_);
    fd_ = -1;
  }
  static json Result(const json& request, json result) {
    return {{"jsonrpc", "2.0"}, {"id", request["id"]}, {"result", result}};
  }

 private:
  int listener_ = -1;
  int fd_ = -1;
  int port_ = 0;
  std::string buffer_;
  std::thread thread_;
};

TEST(ClientTest, CallSendsJsonRpcAndReturnsTheResult) {
  Peer peer([](Peer& p) {
    const json hello = p.ReadRequest();
    EXPECT_EQ(hello["jsonrpc"], "2.0");
    EXPECT_EQ(hello["method"], "hello");
    EXPECT_EQ(hello["params"]["protocol"], 1);
    EXPECT_EQ(hello["params"]["token"], "secret");
    EXPECT_EQ(hello["params"]["client"], "test");
    p.Write(Peer::Result(hello, {{"server", "sigmad"}, {"version", "0.1.0"}}));
    const json stats = p.ReadRequest();
    EXPECT_EQ(stats["method"], "server.stats");
    p.Write(Peer::Result(stats, {{"sessions", 3}}));
    // Call(method, {}) and Call(method): the params go as an object (a
    // braced {} argument is a null json, which the daemon refuses).
    for (int i = 0; i < 2; ++i) {
      const json list = p.ReadRequest();
      EXPECT_EQ(list["params"], json::object()) << list.dump();
      p.Write(Peer::Result(list, {{"jobs", json::array()}}));
    }
  });
  Client c = Client::Connect(peer.address(), 5s);
  EXPECT_EQ(c.Hello("secret", "test")["server"], "sigmad");
  EXPECT_EQ(c.Call("server.stats", json::object())["sessions"], 3);
  EXPECT_TRUE(c.Call("job.list", {})["jobs"].is_array());
  EXPECT_TRUE(c.Call("job.list")["jobs"].is_array());
  EXPECT_EQ(c.in_flight(), 0u);
}

TEST(ClientTest, PipelinedResponsesInAnyOrderAndNotifications) {
  Peer peer([](Peer& p) {
    const json a = p.ReadRequest();
    const json b = p.ReadRequest();
    const json c = p.ReadRequest();
    // Answers out of order, with a notification and a batch between.
    p.Write({{"jsonrpc", "2.0"},
             {"method", "job.progress"},
             {"params", {{"job", "j-1"}, {"iteration", 0}}}});
    p.Write(Peer::Result(c, "c"));
    p.Write(json::array({Peer::Result(a, "a"), Peer::Result(b, "b")}));
  });
  Client c = Client::Connect(peer.address(), 5s);
  std::vector<std::string> notes;
  c.OnNotification([&](const std::string& method, const json& params) {
    notes.push_back(method + " " + params["job"].get<std::string>());
  });
  const std::uint64_t a = c.Send("m", {{"n", 1}});
  const std::uint64_t b = c.Send("m", {{"n", 2}});
  const std::uint64_t d = c.Send("m", {{"n", 3}});
  EXPECT_EQ(c.in_flight(), 3u);
  EXPECT_EQ(c.Receive(b), "b");
  EXPECT_EQ(c.Receive(d), "c");
  EXPECT_EQ(c.Receive(a), "a");
  EXPECT_EQ(notes, std::vector<std::string>{"job.progress j-1"});
  EXPECT_THROW(c.Receive(a), InvalidArgumentError);
}

TEST(ClientTest, SerializedParamsAndSkippedResults) {
  Peer peer([](Peer& p) {
    const json a = p.ReadRequest();
    EXPECT_EQ(a["jsonrpc"], "2.0");
    EXPECT_EQ(a["method"], "session.update");
    EXPECT_EQ(a["params"],
              json({{"session", "s-1"}, {"poses", json::array()}}));
    const json b = p.ReadRequest();
    EXPECT_EQ(b["method"], "odd \"name\"");
    const json c = p.ReadRequest();
    // A result, a notification, an error and a batch.
    p.Write(Peer::Result(b, {{"estimate", {1, 2}}}));
    p.Write({{"jsonrpc", "2.0"},
             {"method", "job.progress"},
             {"params", {{"job", "j-1"}}}});
    p.Write({{"jsonrpc", "2.0"},
             {"id", a["id"]},
             {"error", {{"code", -32001}, {"message", "no session"}}}});
    p.Write(json::array({Peer::Result(c, "c")}));
    const json d = p.ReadRequest();
    p.Write(Peer::Result(d, 5));
  });
  Client c = Client::Connect(peer.address(), 5s);
  int notes = 0;
  c.OnNotification([&](const std::string&, const json&) { ++notes; });
  c.set_skip_results(true);
  const std::uint64_t a =
      c.SendSerialized("session.update", R"({"session":"s-1","poses":[]})");
  const std::uint64_t b = c.SendSerialized("odd \"name\"", "{}");
  const std::uint64_t d = c.Send("m", {{"n", 1}});
  const Response first = c.ReceiveAny();
  EXPECT_EQ(first.id, b);
  EXPECT_TRUE(first.result.is_null());  // skipped
  EXPECT_FALSE(first.error);
  const Response second = c.ReceiveAny();
  EXPECT_EQ(second.id, a);
  ASSERT_TRUE(second.error);  // errors are parsed in full
  EXPECT_EQ(second.error->code(), -32001);
  EXPECT_EQ(second.error->message(), "no session");
  const Response third = c.ReceiveAny();
  EXPECT_EQ(third.id, d);
  EXPECT_EQ(third.result, "c");  // and batches
  EXPECT_EQ(notes, 1);
  c.set_skip_results(false);
  EXPECT_EQ(c.Call("m", json::object()), 5);
}

TEST(ClientTest, ErrorResponsesThrowTheServersCodeAndMessage) {
  Peer peer([](Peer& p) {
    const json r = p.ReadRequest();
    p.Write({{"jsonrpc", "2.0"},
             {"id", r["id"]},
             {"error",
              {{"code", -32001},
               {"message", "no session 's-9'"},
               {"data", {{"session", "s-9"}}}}}});
    const json r2 = p.ReadRequest();
    p.Write(Peer::Result(r2, true));
  });
  Client c = Client::Connect(peer.address(), 5s);
  try {
    c.Call("session.info", {{"session", "s-9"}});
    FAIL();
  } catch (const ClientError& e) {
    EXPECT_EQ(e.code(), -32001);
    EXPECT_EQ(e.message(), "no session 's-9'");
    EXPECT_EQ(e.data()["session"], "s-9");
    EXPECT_FALSE(e.is_transport());
    EXPECT_NE(std::string(e.what()).find("-32001"), std::string::npos);
  }
  // The connection is still usable after an error response.
  EXPECT_EQ(c.Call("x", json::object()), true);
}

TEST(ClientTest, ReceiveAnyAndItsDeadline) {
  Peer peer([](Peer& p) {
    const json r = p.ReadRequest();
    std::this_thread::sleep_for(300ms);
    p.Write(Peer::Result(r, 7));
  });
  Client c = Client::Connect(peer.address(), 5s);
  const std::uint64_t id = c.Send("slow", json::object());
  EXPECT_FALSE(c.ReceiveAnyUntil(std::chrono::steady_clock::now() + 20ms));
  const Response r = c.ReceiveAny();
  EXPECT_EQ(r.id, id);
  EXPECT_EQ(r.result, 7);
  EXPECT_FALSE(r.error);
}

TEST(ClientTest, NoResponseBeforeTheDeadlineIsATransportError) {
  Peer peer([](Peer& p) {
    p.ReadRequest();
    p.ReadRequest();  // until the client gives up and closes
  });
  Client c = Client::Connect(peer.address(), 200ms);
  const auto start = std::chrono::steady_clock::now();
  try {
    c.Call("never", json::object());
    FAIL();
  } catch (const ClientError& e) {
    EXPECT_TRUE(e.is_transport());
    EXPECT_NE(std::string(e.what()).find("no response"), std::string::npos);
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
}

TEST(ClientTest, ClosedConnectionIsATransportErrorThenReconnectSaysHello) {
  int served = 0;
  Peer peer(
      [&](Peer& p) {
        const json hello = p.ReadRequest();
        EXPECT_EQ(hello["method"], "hello");
        EXPECT_EQ(hello["params"]["client"], "test");
        p.Write(Peer::Result(hello, {{"server", "sigmad"}}));
        const json r = p.ReadRequest();
        if (++served == 1) return;  // closes without answering
        p.Write(Peer::Result(r, "second"));
      },
      2);
  Client c = Client::Connect(peer.address(), 2s);
  c.Hello("", "test");
  try {
    c.Call("x", json::object());
    FAIL();
  } catch (const ClientError& e) {
    EXPECT_TRUE(e.is_transport());
    EXPECT_NE(std::string(e.what()).find("closed"), std::string::npos);
  }
  EXPECT_EQ(c.in_flight(), 0u);
  c.Reconnect();
  EXPECT_EQ(c.Call("x", json::object()), "second");
}

TEST(ClientTest, RefusedConnectionIsATransportError) {
  // Bind a port, then close it: nothing listens there.
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  socklen_t len = sizeof(addr);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  ::close(fd);
  try {
    Client::Connect("127.0.0.1:" + std::to_string(ntohs(addr.sin_port)), 2s);
    FAIL();
  } catch (const ClientError& e) {
    EXPECT_TRUE(e.is_transport());
    EXPECT_NE(std::string(e.what()).find("cannot connect"), std::string::npos);
  }
}

}  // namespace
}  // namespace sigmad::client
