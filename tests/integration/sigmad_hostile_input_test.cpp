// Hostile and careless peers against the real daemon: a slowloris, a peer
// that never says hello, idle connections, a connection flood, bad input of
// the classes not covered elsewhere, a peer that does not read its replies,
// and requests that arrive while the server shuts down. Each case checks
// what the peer gets (an error a person can act on, then the close) and that
// a well-behaved connection is served meanwhile. The deadlines are set to
// 1 s so that each case is quick; nothing asserts how long anything took.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "sigmad/data/nav2d.h"
#include "sigmad/graph/factor_type.h"
#include "test_daemon.h"

namespace {

using nlohmann::json;
using sigmad_test::Client;
using sigmad_test::Clock;
using sigmad_test::Daemon;
using sigmad_test::PoseJson;
using sigmad_test::StepFactorsJson;
using std::chrono::milliseconds;
using std::chrono::seconds;

// The misbehaving side: a raw socket that sends any bytes and tells the
// server's close apart from a timeout.
class Peer {
 public:
  // `receive_buffer` > 0: SO_RCVBUF, set before connecting. `source`: the
  // local address to connect from (Linux routes all of 127/8 to lo).
  explicit Peer(int port, int receive_buffer = 0,
                const char* source = nullptr) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    if (source != nullptr) {
      sockaddr_in local{};
      local.sin_family = AF_INET;
      ::inet_pton(AF_INET, source, &local.sin_addr);
      if (::bind(fd_, reinterpret_cast<sockaddr*>(&local), sizeof local) != 0) {
        return;
      }
    }
    if (receive_buffer > 0) {
      ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer,
                   sizeof receive_buffer);
    }
    // A send never blocks the test for long.
    timeval send_timeout{};
    send_timeout.tv_sec = 10;
    ::setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &send_timeout,
                 sizeof send_timeout);
    connected_ = sigmad_test::ConnectToLoopback(fd_, port);
  }
  ~Peer() {
    if (fd_ >= 0) ::close(fd_);
  }
  Peer(const Peer&) = delete;
  Peer& operator=(const Peer&) = delete;

  bool connected() const { return connected_; }
  // Whether the server closed the connection (EOF or reset).
  bool closed() const { return closed_; }

  // Whether every byte was sent.
  bool Send(std::string_view bytes) {
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      const ssize_t n =
          ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return false;
      sent += static_cast<std::size_t>(n);
    }
    return true;
  }
  bool SendLine(const json& message) { return Send(message.dump() + "\n"); }

  // The next line; nullopt on timeout or once the server closed.
  std::optional<std::string> ReadLine(Clock::duration timeout) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      const std::size_t nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      if (closed_) return std::nullopt;
      const auto left =
          std::chrono::duration_cast<milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{fd_, POLLIN, 0};
      const int ready = ::poll(&p, 1, static_cast<int>(left.count()));
      if (ready < 0 && errno == EINTR) continue;
      if (ready <= 0) return std::nullopt;
      char chunk[65536];
      const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        closed_ = true;
        continue;
      }
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }
  // The next line as JSON; null on timeout or close.
  json ReadMessage(Clock::duration timeout = seconds(10)) {
    std::optional<std::string> line = ReadLine(timeout);
    return line ? json::parse(*line) : json();
  }
  // Reads and drops lines until the server closes; whether it did within
  // `timeout`. `lines` counts what was read.
  bool WaitClosed(Clock::duration timeout, std::size_t* lines = nullptr) {
    const auto deadline = Clock::now() + timeout;
    while (!closed_ && Clock::now() < deadline) {
      if (ReadLine(deadline - Clock::now()) && lines) ++*lines;
    }
    return closed_;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
  bool closed_ = false;
  std::string buffer_;
};

json Request(int id, const std::string& method,
             const json& params = json::object()) {
  return {
      {"jsonrpc", "2.0"}, {"id", id}, {"method", method}, {"params", params}};
}

// `message` is an error response with `code` and `id`, whose message is
// long enough to say what to do.
void ExpectError(const json& message, int code, const json& id = nullptr) {
  ASSERT_TRUE(message.is_object() && message.contains("error") &&
              message["error"].is_object())
      << "expected error " << code << ", got " << message.dump();
  const json& error = message["error"];
  EXPECT_EQ(error.value("code", json()), code) << message.dump();
  EXPECT_EQ(message.value("id", json("(no id)")), id) << message.dump();
  const json text = error.value("message", json());
  ASSERT_TRUE(text.is_string()) << message.dump();
  EXPECT_GE(text.get<std::string>().size(), 20u) << message.dump();
}

// Whether the error message of `response` mentions `text`.
bool Contains(const json& response, const std::string& text) {
  const json error =
      response.is_object() ? response.value("error", json()) : json();
  const json message =
      error.is_object() ? error.value("message", json()) : json();
  return message.is_string() &&
         message.get<std::string>().find(text) != std::string::npos;
}

// A well-behaved connection is served.
void ExpectServed(Client& client) {
  const json reply = client.Call("server.stats", json::object(), seconds(20));
  EXPECT_TRUE(reply.is_object() && reply.contains("result")) << reply.dump();
}

// result[key] as a string, "" when absent.
std::string StringOf(const json& result, const std::string& key) {
  return result.is_object() && result.contains(key) && result[key].is_string()
             ? result[key].get<std::string>()
             : std::string();
}

json D1Model() { return {{"odom", {0.1, 0.1, 0.1}}, {"gps", {1.0, 1.0, 0.1}}}; }

// A session holding `traj`, tagged `tag`, streamed in one update.
std::string Stream(Client& client, const sigmad::Trajectory& traj,
                   const std::string& tag) {
  const json created =
      client.Result("session.create", {{"tags", {tag}}, {"model", D1Model()}});
  const std::string id = StringOf(created, "session");
  json poses = json::array();
  json factors = json::array();
  for (std::size_t t = 0; t < traj.num_steps(); ++t) {
    poses.push_back({{"key", t}, {"gt", PoseJson(traj.ground_truth[t])}});
    for (json& f : StepFactorsJson(traj, t)) factors.push_back(std::move(f));
  }
  client.Result("session.update",
                {{"session", id}, {"poses", poses}, {"factors", factors}});
  return id;
}

// A job that outlives the tests that need one busy: tiny Adam steps on the
// trajectories tagged "train" (a 20-pose one converges after ~7,000
// iterations, 2.5 s on a fast machine; a SigmadHostile::kLongSteps one is
// ~10x slower per iteration and 10x smaller steps take longer to converge).
std::string StartLongJob(Client& client) {
  return StringOf(client.Result("learn.start", {{"train", {{"tag", "train"}}},
                                                {"method", "fd"},
                                                {"optimizer", "adam"},
                                                {"lr", 1e-4},
                                                {"iterations", 1000000}}),
                  "job");
}

class SigmadHostile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("sigmad_hostile_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // A d1 trajectory; kLongSteps poses for the long job's training data.
  static constexpr int kLongSteps = 200;
  sigmad::Trajectory Trajectory(int steps = 20) const {
    sigmad::Nav2dOptions options = sigmad::Nav2dOptions::Preset("d1");
    options.trajectories = 1;
    options.steps = steps;
    options.seed = 11;
    return sigmad::GenerateNav2d(options).trajectories[0];
  }

  std::filesystem::path dir_;
};

TEST_F(SigmadHostile, SlowlorisIsCutOffWhileOthersAreServed) {
  Daemon daemon(dir_, {"--frame-timeout-s", "1"});
  ASSERT_GT(daemon.port(), 0);
  Client good(daemon.port());
  Peer slow(daemon.port());
  ASSERT_TRUE(good.connected() && slow.connected());

  // One byte every 250 ms: the line would take over 15 s.
  const std::string frame = Request(1, "hello", {{"protocol", 1}}).dump();
  std::optional<std::string> line;
  std::size_t sent = 0;
  while (!line && sent < frame.size()) {
    slow.Send(frame.substr(sent++, 1));
    ExpectServed(good);
    line = slow.ReadLine(milliseconds(250));
  }
  ASSERT_TRUE(line) << "the slow frame was never cut off";
  EXPECT_LT(sent, frame.size());
  const json error = json::parse(*line);
  ExpectError(error, -32004);
  EXPECT_TRUE(Contains(error, "--frame-timeout-s")) << error.dump();
  EXPECT_TRUE(slow.WaitClosed(seconds(10)));

  // A line sent in two parts within the deadline is answered, and a pause
  // between whole lines is no slow frame.
  Peer split(daemon.port());
  const std::string request = Request(2, "server.stats").dump() + "\n";
  split.Send(request.substr(0, 10));
  std::this_thread::sleep_for(milliseconds(200));
  split.Send(request.substr(10));
  json reply = split.ReadMessage();
  EXPECT_TRUE(reply.contains("result")) << reply.dump();
  std::this_thread::sleep_for(milliseconds(1500));
  split.SendLine(Request(3, "server.stats"));
  reply = split.ReadMessage();
  EXPECT_TRUE(reply.contains("result")) << reply.dump();
  ExpectServed(good);
}

TEST_F(SigmadHostile, HelloDeadlineAndWrongTokenWithATokenConfigured) {
  const std::string token = "hostile-test-token";
  Daemon daemon(dir_, {"--hello-timeout-s", "1"}, token);
  ASSERT_GT(daemon.port(), 0);
  Client good(daemon.port());
  good.Result("hello", {{"protocol", 1}, {"token", token}});

  // Silent, then notifications only (dropped before hello): cut off at the
  // deadline with -32003, then closed.
  Peer silent(daemon.port());
  Peer chatty(daemon.port());
  chatty.SendLine({{"jsonrpc", "2.0"}, {"method", "server.stats"}});
  for (Peer* peer : {&silent, &chatty}) {
    const json error = peer->ReadMessage(seconds(10));
    ExpectError(error, -32003);
    EXPECT_TRUE(Contains(error, "hello")) << error.dump();
    EXPECT_TRUE(peer->WaitClosed(seconds(10)));
  }
  // The authenticated connection outlived the deadline.
  EXPECT_TRUE(good.Result("session.list")["sessions"].is_array());

  // A wrong token: -32003 for the hello, then the close.
  Peer wrong(daemon.port());
  wrong.SendLine(Request(7, "hello", {{"protocol", 1}, {"token", "nope"}}));
  ExpectError(wrong.ReadMessage(), -32003, 7);
  EXPECT_TRUE(wrong.WaitClosed(seconds(10)));
  EXPECT_TRUE(good.Result("session.list")["sessions"].is_array());
}

// Without a token no hello is needed, but a connection must send its first
// request within --hello-timeout-s: a silent one is told and closed, and
// its place is free again.
TEST_F(SigmadHostile, SilentConnectionsAreClosedWithoutAToken) {
  Daemon daemon(dir_, {"--hello-timeout-s", "1", "--max-connections", "2"});
  ASSERT_GT(daemon.port(), 0);
  Client talker(daemon.port());
  EXPECT_TRUE(talker.Result("session.list")["sessions"].is_array());
  Peer silent(daemon.port());
  ASSERT_TRUE(silent.connected());
  const json error = silent.ReadMessage(seconds(10));
  ExpectError(error, -32004);
  EXPECT_TRUE(Contains(error, "--hello-timeout-s")) << error.dump();
  EXPECT_TRUE(silent.WaitClosed(seconds(10)));
  // The connection that sent a request in time outlived the deadline.
  EXPECT_TRUE(talker.Result("session.list")["sessions"].is_array());
  // The silent one's place (of the two) is taken by a newcomer once the
  // server saw it go.
  bool served = false;
  const auto deadline = Clock::now() + seconds(10);
  while (!served && Clock::now() < deadline) {
    Client newcomer(daemon.port());
    const json reply =
        newcomer.Call("session.list", json::object(), seconds(2));
    served = reply.is_object() && reply.contains("result");
    if (!served) std::this_thread::sleep_for(milliseconds(50));
  }
  EXPECT_TRUE(served) << "the silent connection's place never came free";
}

// Idle connections from one address fill its --max-connections-per-peer,
// not the server: a client from another address is served at once.
TEST_F(SigmadHostile, OnePeerCannotTakeEveryConnection) {
  constexpr int kPerPeer = 8;
  Daemon daemon(dir_, {"--max-connections", "16", "--max-connections-per-peer",
                       std::to_string(kPerPeer), "--hello-timeout-s", "120"});
  ASSERT_GT(daemon.port(), 0);
  std::vector<std::unique_ptr<Peer>> flood;
  for (int i = 0; i < 3 * kPerPeer; ++i) {
    flood.push_back(std::make_unique<Peer>(daemon.port(), 0, "127.0.0.1"));
    ASSERT_TRUE(flood.back()->connected());
  }
  // Accepted in order: the first kPerPeer hold places, the rest are told.
  for (std::size_t i = kPerPeer; i < flood.size(); ++i) {
    const json error = flood[i]->ReadMessage(seconds(10));
    ExpectError(error, -32004);
    EXPECT_TRUE(Contains(error, "too many connections")) << error.dump();
    EXPECT_TRUE(Contains(error, "--max-connections-per-peer")) << error.dump();
    EXPECT_TRUE(flood[i]->WaitClosed(seconds(10)));
  }
  Peer other(daemon.port(), 0, "127.0.0.2");
  ASSERT_TRUE(other.connected());
  ASSERT_TRUE(other.SendLine(Request(1, "session.list")));
  const json reply = other.ReadMessage();
  EXPECT_TRUE(reply.contains("result")) << reply.dump();
  // The flood's own places are still held, and served.
  ASSERT_TRUE(flood[0]->SendLine(Request(2, "session.list")));
  EXPECT_TRUE(flood[0]->ReadMessage().contains("result"));
}

TEST_F(SigmadHostile, IdleConnectionsCloseBusyOnesStay) {
  Daemon daemon(dir_, {"--idle-timeout-s", "1"});
  ASSERT_GT(daemon.port(), 0);
  Client busy(daemon.port());
  Stream(busy, Trajectory(kLongSteps), "train");
  const std::string job = StartLongJob(busy);
  ASSERT_FALSE(job.empty());
  Peer idle(daemon.port());

  // A request outstanding for longer than the idle timeout keeps its
  // connection.
  const json waited =
      busy.Result("job.wait", {{"job", job}, {"timeout_s", 2.5}});
  EXPECT_TRUE(waited["state"] == "running" || waited["state"] == "queued")
      << waited.dump();
  EXPECT_EQ(busy.Result("job.cancel", {{"job", job}})["job"], job);
  // Meanwhile the silent one was told and closed.
  const json error = idle.ReadMessage(seconds(10));
  ExpectError(error, -32004);
  EXPECT_TRUE(Contains(error, "--idle-timeout-s")) << error.dump();
  EXPECT_TRUE(idle.WaitClosed(seconds(10)));
  // One that keeps sending is not.
  Client chatty(daemon.port());
  for (int i = 0; i < 8; ++i) {
    ExpectServed(chatty);
    std::this_thread::sleep_for(milliseconds(300));
  }
}

TEST_F(SigmadHostile, ConnectionFloodIsRefusedAndRecovers) {
  Daemon daemon(dir_, {"--max-connections", "4"});
  ASSERT_GT(daemon.port(), 0);
  std::vector<std::unique_ptr<Client>> first;
  for (int i = 0; i < 4; ++i) {
    first.push_back(std::make_unique<Client>(daemon.port()));
    ExpectServed(*first.back());
  }
  std::vector<std::unique_ptr<Peer>> extra;
  for (int i = 0; i < 8; ++i) {
    extra.push_back(std::make_unique<Peer>(daemon.port()));
  }
  for (auto& peer : extra) {
    const json error = peer->ReadMessage(seconds(10));
    ExpectError(error, -32004);
    EXPECT_TRUE(Contains(error, "too many connections")) << error.dump();
    EXPECT_TRUE(peer->WaitClosed(seconds(10)));
  }
  for (auto& client : first) ExpectServed(*client);

  // Two leave: two newcomers are served (once the server saw them go).
  first.resize(2);
  for (int i = 0; i < 2; ++i) {
    bool served = false;
    const auto deadline = Clock::now() + seconds(10);
    while (!served && Clock::now() < deadline) {
      auto client = std::make_unique<Client>(daemon.port());
      const json reply =
          client->Call("hello", {{"protocol", 1}}, milliseconds(2000));
      if (reply.is_object() && reply.contains("result")) {
        first.push_back(std::move(client));
        served = true;
      } else {
        std::this_thread::sleep_for(milliseconds(50));
      }
    }
    EXPECT_TRUE(served) << "newcomer " << i << " was not accepted";
  }
  for (auto& client : first) ExpectServed(*client);
}

// Once a security bug: a frame that owes no reply (a notification) stayed
// outstanding forever, so a connection that had sent one was not released
// when its peer left; such peers that reconnect locked everyone out of
// --max-connections. Each peer here sends notifications (alone, in a batch,
// mixed with a request), leaves, and the next one must get its place.
TEST_F(SigmadHostile, PeersThatSentNotificationsAreReleased) {
  Daemon daemon(dir_, {"--max-connections", "2"});
  ASSERT_GT(daemon.port(), 0);
  Client admin(daemon.port());
  ExpectServed(admin);
  const json note = {{"jsonrpc", "2.0"}, {"method", "server.stats"}};
  const json unknown = {{"jsonrpc", "2.0"}, {"method", "no.such.method"}};
  for (int i = 0; i < 6; ++i) {
    SCOPED_TRACE("peer " + std::to_string(i));
    // The place the previous peer held comes free once the server saw it
    // go; a leak keeps it taken for good.
    std::unique_ptr<Peer> peer;
    json reply;
    const auto deadline = Clock::now() + seconds(10);
    while (Clock::now() < deadline) {
      peer = std::make_unique<Peer>(daemon.port());
      ASSERT_TRUE(peer->connected());
      ASSERT_TRUE(peer->SendLine(Request(1, "session.list")));
      reply = peer->ReadMessage(seconds(5));
      if (reply.contains("result")) break;
      std::this_thread::sleep_for(milliseconds(50));
    }
    ASSERT_TRUE(reply.contains("result")) << "refused: " << reply.dump();
    ASSERT_TRUE(peer->SendLine(note));
    ASSERT_TRUE(peer->SendLine(json::array({note, unknown})));
    ASSERT_TRUE(
        peer->SendLine(json::array({note, Request(2, "session.list")})));
    const json mixed = peer->ReadMessage();
    ASSERT_TRUE(mixed.is_array()) << mixed.dump();
    EXPECT_EQ(mixed.size(), 1u) << "only the request is answered";
  }
  // The last peer left too: the server holds the admin's connection alone.
  std::int64_t open = -1;
  const auto deadline = Clock::now() + seconds(10);
  while (Clock::now() < deadline) {
    open = admin.Result("server.stats")["connections"].get<std::int64_t>();
    if (open == 1) break;
    std::this_thread::sleep_for(milliseconds(50));
  }
  EXPECT_EQ(open, 1);
}

// Classes of bad input not covered by sigmad_server_test (unknown method,
// sigma <= 0, non-JSON, a frame over the limit, a factor to a missing pose)
// nor only by the unit tests: each gets its error, the connection stays
// usable, and another connection is served.
TEST_F(SigmadHostile, BadInputGetsErrorsWhileOthersAreServed) {
  Daemon daemon(dir_, {"--max-batch", "4", "--max-sessions", "2"});
  ASSERT_GT(daemon.port(), 0);
  Client good(daemon.port());
  Peer bad(daemon.port());
  ASSERT_TRUE(bad.connected());
  const auto expect = [&](const std::string& frame, int code,
                          const json& id = nullptr) -> json {
    SCOPED_TRACE(frame.substr(0, 120));
    EXPECT_TRUE(bad.Send(frame + "\n"));
    const json reply = bad.ReadMessage();
    ExpectError(reply, code, id);
    ExpectServed(good);
    return reply;
  };

  // Nesting deeper than 64.
  expect(R"({"jsonrpc":"2.0","id":1,"method":"hello","params":{"x":)" +
             std::string(100, '[') + std::string(100, ']') + "}}",
         -32700);
  // A NUL byte, invalid UTF-8.
  expect(std::string(R"({"jsonrpc":"2.0","id":2,"method":"hello",)"
                     R"("params":{"client":"a)") +
             '\0' + "b\"}}",
         -32700);
  expect(R"({"jsonrpc":"2.0","id":3,"method":"hello","params":{"client":")"
         "\xff\xfe\"}}",
         -32700);
  // A batch over --max-batch.
  json batch = json::array();
  for (int i = 0; i < 5; ++i) batch.push_back(Request(10 + i, "server.stats"));
  expect(batch.dump(), -32600);
  // Ill-typed params.
  json reply = expect(Request(4, "session.create", {{"model", "odom"}}).dump(),
                      -32602, 4);
  EXPECT_TRUE(reply["error"]["data"].contains("field")) << reply.dump();
  // A number too large for a double (JSON's only non-finite number): a
  // parse error with id null that names the number's byte (PROTOCOL.md);
  // the connection goes on.
  {
    ASSERT_TRUE(
        bad.Send(R"({"jsonrpc":"2.0","id":5,"method":"session.create",)"
                 R"("params":{"model":{"odom":[1e999,1,1],"gps":[1,1,1]}}})"
                 "\n"));
    reply = bad.ReadMessage();
    ExpectError(reply, -32700);
    EXPECT_TRUE(Contains(reply, "at byte 77")) << reply.dump();
    ExpectServed(good);
  }
  // A factor type that does not exist, in a model and in an update.
  expect(Request(6, "session.create",
                 {{"model", {{"odom", {1, 1, 1}}, {"lidar", {1, 1, 1}}}}})
             .dump(),
         -32602, 6);
  ASSERT_TRUE(
      bad.SendLine(Request(7, "session.create", {{"model", D1Model()}})));
  const json created = bad.ReadMessage();
  ASSERT_TRUE(created.contains("result")) << created.dump();
  const std::string session = created["result"]["session"];
  expect(Request(8, "session.update",
                 {{"session", session},
                  {"poses", {{{"key", 0}}}},
                  {"factors",
                   {{{"type", "lidar"}, {"keys", {0}}, {"z", {0, 0, 0}}}}}})
             .dump(),
         -32602, 8);
  // Sessions over --max-sessions.
  good.Result("session.create", {{"model", D1Model()}});
  reply = expect(Request(9, "session.create", {{"model", D1Model()}}).dump(),
                 -32004, 9);
  EXPECT_TRUE(Contains(reply, "session")) << reply.dump();

  // The bad connection was never closed.
  ASSERT_TRUE(bad.SendLine(Request(20, "server.stats")));
  reply = bad.ReadMessage();
  EXPECT_TRUE(reply.contains("result")) << reply.dump();
}

// A peer that sends requests and never reads: dropped once its replies
// queue over --max-output-bytes (no error line: there is no room for one).
TEST_F(SigmadHostile, PeerThatDoesNotReadIsDropped) {
  Daemon daemon(dir_, {"--max-output-bytes", "65536"});
  ASSERT_GT(daemon.port(), 0);
  Client good(daemon.port());
  // session.list then answers ~4 KB per request of ~60 bytes.
  for (int i = 0; i < 40; ++i) {
    good.Result("session.create", {{"name", "session-" + std::to_string(i)},
                                   {"tags", {"a", "b"}},
                                   {"model", D1Model()}});
  }
  Peer deaf(daemon.port(), 4096);
  ASSERT_TRUE(deaf.connected());
  constexpr int kRequests = 5000;  // ~20 MB of replies
  std::string burst;
  for (int i = 0; i < kRequests; ++i) {
    burst += Request(i, "session.list").dump() + "\n";
    if (burst.size() > 32768 || i + 1 == kRequests) {
      if (!deaf.Send(burst)) break;  // dropped already
      burst.clear();
    }
  }
  ExpectServed(good);
  std::size_t lines = 0;
  EXPECT_TRUE(deaf.WaitClosed(seconds(30), &lines));
  EXPECT_LT(lines, static_cast<std::size_t>(kRequests));
  ExpectServed(good);
}

// Requests sent while the server shuts down get a reply each, in order and
// without gaps, until the close: a result, or -32005 busy with their id for
// those read once the drain began (how many of those depends on timing:
// the drain starts 200 ms after server.shutdown and the connection closes
// 1 s later). A job.wait open at the shutdown is answered at its start.
TEST_F(SigmadHostile, RequestsDuringShutdownGetBusy) {
  Daemon daemon(dir_, {});
  ASSERT_GT(daemon.port(), 0);
  Client admin(daemon.port());
  const std::string session = Stream(admin, Trajectory(kLongSteps), "train");
  const std::string job = StartLongJob(admin);
  Peer peer(daemon.port());
  ASSERT_TRUE(peer.SendLine(
      Request(999, "job.wait", {{"job", job}, {"timeout_s", 3600}})));
  ASSERT_TRUE(
      peer.SendLine(Request(1, "session.info", {{"session", session}})));
  ASSERT_TRUE(peer.ReadMessage().contains("result"));

  EXPECT_EQ(admin.Result("server.shutdown")["shutting_down"], true);
  std::map<int, json> replies;
  int next = 2;
  const auto deadline = Clock::now() + seconds(15);
  while (!peer.closed() && Clock::now() < deadline) {
    peer.SendLine(Request(next++, "session.info", {{"session", session}}));
    while (std::optional<std::string> line = peer.ReadLine(milliseconds(50))) {
      json reply = json::parse(*line);
      if (reply["id"].is_number_integer()) replies[reply["id"]] = reply;
    }
  }
  ASSERT_TRUE(peer.closed());
  int busy = 0;
  int answered_before = 1;  // ids answered with no gap
  for (const auto& [id, reply] : replies) {
    if (id == 999) continue;
    EXPECT_EQ(id, answered_before + 1)
        << "request " << answered_before + 1 << " got no reply";
    answered_before = id;
    if (reply.contains("result")) {
      EXPECT_EQ(busy, 0) << "a result after a busy reply: " << reply.dump();
      continue;
    }
    ExpectError(reply, -32005, id);
    EXPECT_TRUE(Contains(reply, "shutting down")) << reply.dump();
    ++busy;
  }
  // The job.wait open at the shutdown is answered with the job as it was
  // (once it got no reply at all: its timer died with the daemon).
  ASSERT_TRUE(replies.contains(999)) << "the open job.wait got no reply";
  const json waited = replies[999];
  ASSERT_TRUE(waited.contains("result")) << waited.dump();
  EXPECT_EQ(waited["result"]["job"], job);
  EXPECT_TRUE(waited["result"]["state"] == "running" ||
              waited["result"]["state"] == "queued")
      << waited.dump();
  EXPECT_EQ(daemon.Wait(seconds(20)), std::optional<int>(0));
}

// Once a bug: a connection whose job.wait was answered at the drain's
// start closed at once, without replies to what its peer sent next. Now
// every request read after the drain began gets -32005 with its own id on
// every connection, whatever was outstanding on it (a batch's in one array,
// a notification none), until the connection closes 1 s after the drain
// began. The drain's start is seen, not timed: a probe is sent until one
// is answered busy.
TEST_F(SigmadHostile, EveryRequestReadInTheDrainGetsBusy) {
  Daemon daemon(dir_, {});
  ASSERT_GT(daemon.port(), 0);
  Client admin(daemon.port());
  Stream(admin, Trajectory(kLongSteps), "train");
  const std::string job = StartLongJob(admin);
  Peer waiting(daemon.port());
  Peer idle(daemon.port());
  ASSERT_TRUE(waiting.SendLine(
      Request(999, "job.wait", {{"job", job}, {"timeout_s", 3600}})));
  ASSERT_TRUE(idle.SendLine(Request(1, "session.list")));
  ASSERT_TRUE(idle.ReadMessage().contains("result"));
  // The job.wait is outstanding once a later request on its connection is
  // answered (a connection's frames are dispatched in order).
  ASSERT_TRUE(waiting.SendLine(Request(1, "session.list")));
  ASSERT_TRUE(waiting.ReadMessage().contains("result"));

  daemon.Signal(SIGTERM);
  const json waited = waiting.ReadMessage();
  ASSERT_TRUE(waited.contains("result")) << waited.dump();
  EXPECT_EQ(waited["id"], 999);
  const json note = {{"jsonrpc", "2.0"}, {"method", "server.stats"}};
  for (Peer* peer : {&waiting, &idle}) {
    SCOPED_TRACE(peer == &waiting ? "the job.wait's connection" : "idle");
    // Probes, 20 ms apart, until the drain answers one busy.
    bool draining = false;
    for (int id = 100; !draining && id < 600; ++id) {
      if (id > 100) std::this_thread::sleep_for(milliseconds(20));
      ASSERT_TRUE(peer->SendLine(Request(id, "server.stats")));
      const json reply = peer->ReadMessage();
      ASSERT_FALSE(reply.is_null()) << "closed before the drain's busy";
      EXPECT_EQ(reply["id"], id) << reply.dump();
      draining = reply.contains("error");
      if (draining) ExpectError(reply, -32005, id);
    }
    ASSERT_TRUE(draining);
    ASSERT_TRUE(peer->SendLine(Request(10, "session.list")));
    ASSERT_TRUE(peer->SendLine(json::array(
        {Request(11, "server.stats"), note, Request(12, "job.list")})));
    ASSERT_TRUE(peer->SendLine(note));
    ASSERT_TRUE(peer->SendLine(Request(13, "server.stats")));
    const json single = peer->ReadMessage();
    ExpectError(single, -32005, 10);
    EXPECT_TRUE(Contains(single, "shutting down")) << single.dump();
    const json batch = peer->ReadMessage();
    ASSERT_TRUE(batch.is_array() && batch.size() == 2) << batch.dump();
    ExpectError(batch[0], -32005, 11);
    ExpectError(batch[1], -32005, 12);
    // The notification owed nothing: the next line answers 13.
    ExpectError(peer->ReadMessage(), -32005, 13);
  }
  for (Peer* peer : {&waiting, &idle}) {
    std::size_t lines = 0;
    EXPECT_TRUE(peer->WaitClosed(seconds(10), &lines));
    EXPECT_EQ(lines, 0u);
  }
  EXPECT_EQ(daemon.Wait(seconds(20)), std::optional<int>(0));
}

}  // namespace
