#include "sigmad/proto/dispatcher.h"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "sigmad/error.h"

namespace sigmad {
namespace {

using nlohmann::json;

// Collects the lines a dispatcher sends, from any thread, and counts the
// frames it finished (with a line or with the empty "no response").
class Sink {
 public:
  std::function<void(std::string)> Send() {
    return [this](std::string line) {
      std::lock_guard lock(mutex_);
      ++outcomes_;
      if (!line.empty()) lines_.push_back(std::move(line));
      changed_.notify_all();
    };
  }
  std::vector<std::string> Lines() {
    std::lock_guard lock(mutex_);
    return lines_;
  }
  int Outcomes() {
    std::lock_guard lock(mutex_);
    return outcomes_;
  }
  // Waits (up to 10 s) for n lines.
  std::vector<std::string> WaitFor(std::size_t n) {
    std::unique_lock lock(mutex_);
    changed_.wait_for(lock, std::chrono::seconds(10),
                      [&] { return lines_.size() >= n; });
    return lines_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::string> lines_;
  int outcomes_ = 0;
};

class DispatcherTest : public ::testing::Test {
 protected:
  DispatcherTest() { RegisterAll(dispatcher_); }

  static void RegisterAll(Dispatcher& dispatcher) {
    dispatcher.Register(
        "echo", [](const json& params, const std::shared_ptr<ConnectionState>&,
                   Responder responder) { responder.Result(params); });
    dispatcher.Register(
        "throw", [](const json& params, const std::shared_ptr<ConnectionState>&,
                    Responder) {
          const std::string kind = params.value("kind", "");
          if (kind == "invalid") throw InvalidArgumentError("sigma <= 0");
          if (kind == "path") {
            throw InvalidArgumentError(
                "params.poses[3].key: expected 4 (poses are numbered in "
                "arrival order)");
          }
          if (kind == "indeterminate") {
            throw IndeterminateSystemError(7, "pose 7 is unconstrained");
          }
          if (kind == "rpc") {
            throw RpcError(RpcErrorCode::kUnknownSession, "no session \"s-9\"");
          }
          if (kind == "int") throw 42;
          throw std::logic_error("broken invariant");
        });
    dispatcher.Register(
        "hello",
        [](const json& params, const std::shared_ptr<ConnectionState>& c,
           Responder responder) {
          if (params.value("token", "") != "secret") {
            throw RpcError(RpcErrorCode::kUnauthorized, "wrong token");
          }
          c->authenticated = true;
          responder.Result({{"server", "sigmad"}});
        },
        /*public_method=*/true);
  }

  // The one response line to a frame, parsed (null if none was sent).
  json Call(std::string_view frame) {
    Sink sink;
    dispatcher_.HandleFrame(frame, connection_, sink.Send());
    // Every frame is finished exactly once, answered or not: the transport
    // counts on it to release a connection.
    EXPECT_EQ(sink.Outcomes(), 1) << frame;
    const std::vector<std::string> lines = sink.Lines();
    EXPECT_LE(lines.size(), 1u);
    return lines.empty() ? json(nullptr) : json::parse(lines[0]);
  }

  static int Code(const json& response) {
    return response.at("error").at("code").get<int>();
  }

  Dispatcher dispatcher_{DispatcherOptions{}};
  std::shared_ptr<ConnectionState> connection_ =
      std::make_shared<ConnectionState>();
};

TEST_F(DispatcherTest, AnswersARequest) {
  const json response =
      Call(R"({"jsonrpc":"2.0","id":1,"method":"echo","params":{"a":[1]}})");
  EXPECT_EQ(response,
            json({{"jsonrpc", "2.0"}, {"id", 1}, {"result", {{"a", {1}}}}}));
}

TEST_F(DispatcherTest, EchoesIdsOfEveryAllowedKind) {
  for (const char* id : {"\"abc\"", "0", "-3", "2.5", "1e3", "null"}) {
    const json response = Call(std::string(R"({"jsonrpc":"2.0","id":)") + id +
                               R"(,"method":"echo"})");
    EXPECT_EQ(response.at("id"), json::parse(id)) << id;
    EXPECT_EQ(response.at("result"), json::object()) << "params default {}";
  }
}

TEST_F(DispatcherTest, IdsComeBackAsPROTOCOLmdSays) {
  const auto echoed = [&](const std::string& id) {
    Sink sink;
    dispatcher_.HandleFrame(
        R"({"jsonrpc":"2.0","id":)" + id + R"(,"method":"echo"})", connection_,
        sink.Send());
    const std::string line = sink.Lines().at(0);
    const std::size_t at = line.find("\"id\":") + 5;
    return line.substr(at, line.find(',', at) - at);
  };
  EXPECT_EQ(echoed(R"("007")"), R"("007")");
  EXPECT_EQ(echoed("18446744073709551615"), "18446744073709551615");
  EXPECT_EQ(echoed("-9223372036854775808"), "-9223372036854775808");
  EXPECT_EQ(echoed("1e2"), "100.0");
  EXPECT_EQ(echoed("2.50"), "2.5");
  EXPECT_EQ(echoed("123456789012345678901234567890"), "1.2345678901234568e+29");
}

TEST_F(DispatcherTest, ParamsMayBeAnArray) {
  EXPECT_EQ(Call(R"({"jsonrpc":"2.0","id":1,"method":"echo","params":[1,2]})")
                .at("result"),
            json({1, 2}));
}

TEST_F(DispatcherTest, NotificationsGetNoResponse) {
  EXPECT_TRUE(
      Call(R"({"jsonrpc":"2.0","method":"echo","params":{}})").is_null());
  EXPECT_TRUE(Call(R"({"jsonrpc":"2.0","method":"nope"})").is_null());
  EXPECT_TRUE(
      Call(R"({"jsonrpc":"2.0","method":"throw","params":{"kind":"x"}})")
          .is_null());
}

TEST_F(DispatcherTest, NotificationAnsweredLaterIsFinishedOnlyThen) {
  std::thread worker;
  dispatcher_.Register(
      "later", [&](const json&, const std::shared_ptr<ConnectionState>&,
                   Responder responder) {
        worker = std::thread([responder]() mutable {
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
          responder.Result(1);
        });
      });
  Sink sink;
  dispatcher_.HandleFrame(R"({"jsonrpc":"2.0","method":"later"})", connection_,
                          sink.Send());
  EXPECT_EQ(sink.Outcomes(), 0) << "still being worked on";
  worker.join();
  EXPECT_EQ(sink.Outcomes(), 1);
  EXPECT_TRUE(sink.Lines().empty()) << "a notification's result is dropped";
}

TEST_F(DispatcherTest, BlankFramesAreIgnored) {
  EXPECT_TRUE(Call("").is_null());
  EXPECT_TRUE(Call(" \t ").is_null());
}

TEST_F(DispatcherTest, ParseErrorsHaveIdNull) {
  for (const char* bad : {"{", "{\"jsonrpc\":\"2.0\",\"id\":1,", "[1,]"}) {
    const json response = Call(bad);
    EXPECT_EQ(Code(response), -32700) << bad;
    EXPECT_TRUE(response.at("id").is_null());
    EXPECT_EQ(response.at("jsonrpc"), "2.0");
  }
  EXPECT_EQ(Code(Call(std::string(65, '[') + std::string(65, ']'))), -32700);
  EXPECT_EQ(Code(Call(std::string(200000, '['))), -32700);
  EXPECT_EQ(Code(Call(std::string("{\"a\":\"\0\"}", 10))), -32700);
  EXPECT_EQ(Code(Call("\"\xff\"")), -32700);
}

TEST_F(DispatcherTest, RejectsInvalidEnvelopes) {
  struct Case {
    const char* frame;
    json id;  // echoed when it can be known
  };
  const Case cases[] = {
      {R"(1)", nullptr},
      {R"("echo")", nullptr},
      {R"({})", nullptr},
      {R"({"id":1,"method":"echo"})", 1},
      {R"({"jsonrpc":"1.0","id":1,"method":"echo"})", 1},
      {R"({"jsonrpc":2.0,"id":1,"method":"echo"})", 1},
      {R"({"jsonrpc":"2.0","id":1})", 1},
      {R"({"jsonrpc":"2.0","id":1,"method":7})", 1},
      {R"({"jsonrpc":"2.0","id":1,"method":"echo","params":3})", 1},
      {R"({"jsonrpc":"2.0","id":1,"method":"echo","params":"x"})", 1},
      {R"({"jsonrpc":"2.0","id":1,"method":"echo","params":null})", 1},
      {R"({"jsonrpc":"2.0","id":{"a":1},"method":"echo"})", nullptr},
      {R"({"jsonrpc":"2.0","id":[1],"method":"echo"})", nullptr},
      {R"({"jsonrpc":"2.0","id":true,"method":"echo"})", nullptr},
      {R"({"jsonrpc":"2.0","id":"x","method":"echo","extra":1})", "x"},
      // Invalid even without an id: answered, never taken as a notification.
      {R"({"jsonrpc":"2.0","method":"echo","params":1})", nullptr},
  };
  for (const Case& c : cases) {
    const json response = Call(c.frame);
    ASSERT_FALSE(response.is_null()) << c.frame;
    EXPECT_EQ(Code(response), -32600) << c.frame;
    EXPECT_EQ(response.at("id"), c.id) << c.frame;
    EXPECT_FALSE(response.contains("result"));
  }
}

TEST_F(DispatcherTest, UnknownMethod) {
  const json response = Call(R"({"jsonrpc":"2.0","id":"q","method":"nope"})");
  EXPECT_EQ(Code(response), -32601);
  EXPECT_EQ(response.at("id"), "q");
  EXPECT_EQ(response.at("error").at("data").at("method"), "nope");
}

TEST_F(DispatcherTest, SynchronousExceptionsBecomeErrors) {
  const auto call = [&](const char* kind) {
    return Call(std::string(R"({"jsonrpc":"2.0","id":5,"method":"throw",)") +
                R"("params":{"kind":")" + kind + "\"}}");
  };
  EXPECT_EQ(Code(call("invalid")), -32602);
  EXPECT_EQ(call("invalid").at("error").at("message"), "sigma <= 0");
  // Every -32602 says which field is to blame: the path its message starts
  // with, else the params as a whole (once, engine errors had no data).
  EXPECT_EQ(call("invalid").at("error").at("data"),
            json({{"field", "params"}}));
  EXPECT_EQ(call("path").at("error").at("data"),
            json({{"field", "params.poses[3].key"}}));
  const json indeterminate = call("indeterminate");
  EXPECT_EQ(Code(indeterminate), -32010);
  EXPECT_EQ(indeterminate.at("error").at("data"), json({{"key", 7}}));
  EXPECT_EQ(Code(call("rpc")), -32001);
  EXPECT_EQ(Code(call("int")), -32603);
  const json internal = call("logic");
  EXPECT_EQ(Code(internal), -32603);
  EXPECT_EQ(internal.at("id"), 5);
  EXPECT_EQ(internal.at("error").at("data").at("detail"), "broken invariant");
}

TEST_F(DispatcherTest, FirstOutcomeWins) {
  dispatcher_.Register("twice",
                       [](const json&, const std::shared_ptr<ConnectionState>&,
                          Responder responder) {
                         Responder copy = responder;
                         copy.Result(1);
                         EXPECT_TRUE(responder.answered());
                         responder.Result(2);
                         responder.Error(RpcError(RpcErrorCode::kBusy, "late"));
                         throw std::runtime_error("after the answer: ignored");
                       });
  Sink sink;
  dispatcher_.HandleFrame(R"({"jsonrpc":"2.0","id":1,"method":"twice"})",
                          connection_, sink.Send());
  const auto lines = sink.Lines();
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(json::parse(lines[0]).at("result"), 1);
}

TEST_F(DispatcherTest, DroppedResponderAnswersInternalError) {
  dispatcher_.Register(
      "drop",
      [](const json&, const std::shared_ptr<ConnectionState>&, Responder) {});
  const json response = Call(R"({"jsonrpc":"2.0","id":3,"method":"drop"})");
  EXPECT_EQ(Code(response), -32603);
  EXPECT_EQ(response.at("id"), 3);
}

TEST_F(DispatcherTest, AnswersLaterFromAnotherThread) {
  std::vector<std::thread> threads;
  std::mutex threads_mutex;
  dispatcher_.Register(
      "later", [&](const json& params, const std::shared_ptr<ConnectionState>&,
                   Responder responder) {
        const int value = params.at(0).get<int>();
        std::lock_guard lock(threads_mutex);
        threads.emplace_back([responder, value]() mutable {
          std::this_thread::sleep_for(std::chrono::milliseconds(20 - value));
          if (value == 3) {
            responder.Fail(
                std::make_exception_ptr(NotFoundError("no pose with key 3")));
          } else {
            responder.Result(value * 10);
          }
        });
      });
  Sink sink;
  dispatcher_.HandleFrame(R"({"jsonrpc":"2.0","id":1,"method":"later",
                              "params":[1]})",
                          connection_, sink.Send());
  EXPECT_TRUE(sink.Lines().empty()) << "answered later, not yet";
  const auto lines = sink.WaitFor(1);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(json::parse(lines[0]).at("result"), 10);

  // A batch: answers arrive out of order, the line keeps request order.
  Sink batch_sink;
  std::string batch = "[";
  for (int i = 0; i < 10; ++i) {
    batch += (i ? "," : "") + std::string(R"({"jsonrpc":"2.0","id":)") +
             std::to_string(i) + R"(,"method":"later","params":[)" +
             std::to_string(i) + "]}";
  }
  batch += R"(,{"jsonrpc":"2.0","method":"later","params":[4]}])";
  dispatcher_.HandleFrame(batch, connection_, batch_sink.Send());
  const auto batch_lines = batch_sink.WaitFor(1);
  {
    std::lock_guard lock(threads_mutex);
    for (std::thread& t : threads) t.join();
  }
  ASSERT_EQ(batch_sink.Lines().size(), 1u);
  const json responses = json::parse(batch_lines[0]);
  ASSERT_EQ(responses.size(), 10u);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(responses[i].at("id"), i);
    if (i == 3) {
      EXPECT_EQ(Code(responses[i]), -32602);
    } else {
      EXPECT_EQ(responses[i].at("result"), i * 10);
    }
  }
}

TEST_F(DispatcherTest, MixedBatch) {
  const json responses = Call(R"([
      {"jsonrpc":"2.0","id":1,"method":"echo","params":{"x":1}},
      {"jsonrpc":"2.0","method":"echo"},
      {"jsonrpc":"2.0","id":2,"method":"nope"},
      1,
      [],
      {"jsonrpc":"2.0","id":3,"method":"throw","params":{"kind":"invalid"}},
      {"jsonrpc":"2.0","id":"last","method":"echo"}])");
  ASSERT_TRUE(responses.is_array());
  ASSERT_EQ(responses.size(), 6u);
  EXPECT_EQ(responses[0].at("result"), json({{"x", 1}}));
  EXPECT_EQ(Code(responses[1]), -32601);
  EXPECT_EQ(Code(responses[2]), -32600);
  EXPECT_TRUE(responses[2].at("id").is_null());
  EXPECT_EQ(Code(responses[3]), -32600);
  EXPECT_EQ(Code(responses[4]), -32602);
  EXPECT_EQ(responses[5].at("id"), "last");
}

TEST_F(DispatcherTest, AllNotificationBatchGetsNoResponse) {
  EXPECT_TRUE(Call(R"([{"jsonrpc":"2.0","method":"echo"},
                       {"jsonrpc":"2.0","method":"nope"}])")
                  .is_null());
}

TEST_F(DispatcherTest, EmptyBatchIsInvalid) {
  const json response = Call("[]");
  ASSERT_TRUE(response.is_object());
  EXPECT_EQ(Code(response), -32600);
  EXPECT_TRUE(response.at("id").is_null());
}

TEST_F(DispatcherTest, BatchOverTheLimitIsInvalid) {
  Dispatcher small(DispatcherOptions{.max_batch = 3});
  RegisterAll(small);
  const std::string request = R"({"jsonrpc":"2.0","id":1,"method":"echo"})";
  Sink sink;
  small.HandleFrame("[" + request + "," + request + "," + request + "]",
                    connection_, sink.Send());
  small.HandleFrame(
      "[" + request + "," + request + "," + request + "," + request + "]",
      connection_, sink.Send());
  const auto lines = sink.Lines();
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(json::parse(lines[0]).size(), 3u);
  const json over = json::parse(lines[1]);
  EXPECT_EQ(Code(over), -32600);
  EXPECT_NE(over.at("error").at("message").get<std::string>().find("limit"),
            std::string::npos);
}

TEST_F(DispatcherTest, MaxDepthOption) {
  Dispatcher shallow(DispatcherOptions{.max_depth = 2});
  RegisterAll(shallow);
  Sink sink;
  shallow.HandleFrame(R"({"jsonrpc":"2.0","id":1,"method":"echo","params":{}})",
                      connection_, sink.Send());
  shallow.HandleFrame(
      R"({"jsonrpc":"2.0","id":1,"method":"echo","params":{"a":[]}})",
      connection_, sink.Send());
  const auto lines = sink.Lines();
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_TRUE(json::parse(lines[0]).contains("result"));
  EXPECT_EQ(Code(json::parse(lines[1])), -32700);
}

TEST_F(DispatcherTest, RequireHelloGatesNonPublicMethods) {
  Dispatcher gated(DispatcherOptions{.require_hello = true});
  RegisterAll(gated);
  const auto call = [&](const std::string& frame) {
    Sink sink;
    gated.HandleFrame(frame, connection_, sink.Send());
    const auto lines = sink.Lines();
    return lines.empty() ? json(nullptr) : json::parse(lines.at(0));
  };
  const std::string echo = R"({"jsonrpc":"2.0","id":1,"method":"echo"})";
  const json before = call(echo);
  EXPECT_EQ(Code(before), -32003);
  EXPECT_EQ(before.at("id"), 1);
  EXPECT_TRUE(call(R"({"jsonrpc":"2.0","method":"echo"})").is_null());
  // Unknown methods are still unknown.
  EXPECT_EQ(Code(call(R"({"jsonrpc":"2.0","id":1,"method":"nope"})")), -32601);
  EXPECT_EQ(Code(call(R"({"jsonrpc":"2.0","id":2,"method":"hello",
                         "params":{"token":"wrong"}})")),
            -32003);
  EXPECT_FALSE(connection_->authenticated);
  EXPECT_EQ(call(R"({"jsonrpc":"2.0","id":2,"method":"hello",
                    "params":{"token":"secret"}})")
                .at("result")
                .at("server"),
            "sigmad");
  EXPECT_TRUE(call(echo).contains("result"));
  // Another connection is not authenticated.
  Sink sink;
  gated.HandleFrame(echo, std::make_shared<ConnectionState>(), sink.Send());
  EXPECT_EQ(Code(json::parse(sink.Lines().at(0))), -32003);
}

TEST_F(DispatcherTest, WithoutRequireHelloEverythingIsAnswered) {
  EXPECT_TRUE(
      Call(R"({"jsonrpc":"2.0","id":1,"method":"echo"})").contains("result"));
}

TEST(DispatcherLinesTest, NotificationAndErrorLines) {
  EXPECT_EQ(
      json::parse(Dispatcher::Notification("job.progress", {{"job", "j-1"}})),
      json({{"jsonrpc", "2.0"},
            {"method", "job.progress"},
            {"params", {{"job", "j-1"}}}}));
  const std::string line = Dispatcher::ErrorLine(
      RpcError(RpcErrorCode::kLimitExceeded, "frame over 1 MiB"));
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_EQ(
      json::parse(line),
      json({{"jsonrpc", "2.0"},
            {"id", nullptr},
            {"error", {{"code", -32004}, {"message", "frame over 1 MiB"}}}}));
  // Invalid UTF-8 in a result is replaced, not thrown.
  EXPECT_NO_THROW(DumpLine(json("bad \xff")));
}

TEST(DispatcherLinesTest, ResultTextIsTheLineOfTheSameResult) {
  const json result = {{"b", {1.5, -0.0, 1e-7}}, {"a", "x\u00e9"}, {"c", 7}};
  for (const json& id : {json(0), json(18446744073709551615ull), json(-3),
                         json(2.5), json("req \"1\""), json(nullptr)}) {
    std::string as_dom;
    std::string as_text;
    Responder(id, false, [&](std::string line) {
      as_dom = line;
    }).Result(result);
    Responder(id, false, [&](std::string line) {
      as_text = line;
    }).ResultText(DumpLine(result));
    EXPECT_EQ(as_text, as_dom) << id;
    EXPECT_EQ(as_dom,
              DumpLine({{"jsonrpc", "2.0"}, {"id", id}, {"result", result}}));
  }
  std::string notified = "unset";
  Responder(1, true, [&](std::string line) {
    notified = line;
  }).ResultText("{}");
  EXPECT_EQ(notified, "") << "a notification's outcome is dropped";
}

TEST_F(DispatcherTest, FastPathTakesTheFramesItAnswersAndLeavesTheRest) {
  std::vector<std::string> seen;
  dispatcher_.SetFastPath([&](std::string_view frame,
                              const std::shared_ptr<ConnectionState>&,
                              std::function<void(std::string)>& send) {
    seen.emplace_back(frame);
    if (frame.find("fast") == std::string_view::npos) return false;
    send("fast reply");
    return true;
  });
  Sink sink;
  dispatcher_.HandleFrame(R"({"fast":1})", connection_, sink.Send());
  EXPECT_EQ(sink.Lines(), std::vector<std::string>{"fast reply"});
  // Declined: answered by the strict path, with `send` still whole.
  EXPECT_EQ(Call(R"({"jsonrpc":"2.0","id":1,"method":"echo","params":[2]})")
                .at("result"),
            json({2}));
  EXPECT_EQ(seen.size(), 2u);
  EXPECT_TRUE(Call("  ").is_null());
  EXPECT_EQ(seen.size(), 2u) << "blank frames are not offered";
  dispatcher_.SetFastPath(nullptr);
  EXPECT_EQ(Code(Call(R"({"fast":1})")), -32600);
}

TEST(DispatcherFastPathTest, NotOfferedBeforeHelloWhenATokenIsRequired) {
  Dispatcher gated(DispatcherOptions{.require_hello = true});
  int offered = 0;
  gated.SetFastPath([&](std::string_view,
                        const std::shared_ptr<ConnectionState>&,
                        std::function<void(std::string)>&) {
    ++offered;
    return false;
  });
  auto connection = std::make_shared<ConnectionState>();
  Sink sink;
  gated.HandleFrame(R"({"jsonrpc":"2.0","id":1,"method":"x"})", connection,
                    sink.Send());
  EXPECT_EQ(offered, 0);
  connection->authenticated = true;
  gated.HandleFrame(R"({"jsonrpc":"2.0","id":1,"method":"x"})", connection,
                    sink.Send());
  EXPECT_EQ(offered, 1);
}

}  // namespace
}  // namespace sigmad
