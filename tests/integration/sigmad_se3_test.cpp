// An se3 session against the real daemon over a socket on 127.0.0.1: SE(3)
// poses and 3D factors streamed in, a 2D factor refused naming its field,
// and a SIGKILL and restart bringing the session back bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "daemon_test_fixture.h"
#include "test_daemon.h"

namespace {

using nlohmann::json;
using sigmad_test::Client;
using sigmad_test::Daemon;

class SigmadSe3 : public sigmad::testing::DaemonTest {
 protected:
  SigmadSe3() : DaemonTest("sigmad_se3_test_") {}
};

// [x, y, z, qw, qx, qy, qz] of a pose yawed by `yaw` at (x, y, z).
json Pose3(double x, double y, double z, double yaw) {
  return {x, y, z, std::cos(yaw / 2), 0.0, 0.0, std::sin(yaw / 2)};
}

json Update(const std::string& id, std::size_t t) {
  json factors = json::array();
  if (t == 0) {
    factors.push_back(
        {{"type", "prior3"}, {"keys", {0}}, {"z", Pose3(0, 0, 0, 0)}});
  } else {
    factors.push_back({{"type", "odom3"},
                       {"keys", {t - 1, t}},
                       {"z", Pose3(1.0, 0.02, 0.1, 0.05)},
                       {"sigmas", {0.05, 0.05, 0.05, 0.01, 0.01, 0.01}}});
  }
  if (t % 3 == 0) {
    factors.push_back({{"type", "altitude"},
                       {"keys", {t}},
                       {"z", 0.1 * static_cast<double>(t)},
                       {"sigmas", {0.2}}});
  }
  return {{"session", id},
          {"poses", {{{"key", t}}}},
          {"factors", std::move(factors)}};
}

TEST_F(SigmadSe3, StreamsRefusesAndComesBackAfterAKill) {
  json before;
  {
    Daemon daemon(dir_, {});
    ASSERT_GT(daemon.port(), 0);
    Client client(daemon.port());
    const json created = client.Result(
        "session.create",
        {{"space", "se3"},
         {"model", {{"prior3", {0.01, 0.01, 0.01, 0.01, 0.01, 0.01}}}}});
    EXPECT_EQ(created["space"], "se3");
    const std::string id = created["session"];
    for (std::size_t t = 0; t < 12; ++t) {
      const json r = client.Result("session.update", Update(id, t));
      ASSERT_EQ(r["estimate"][0]["pose"].size(), 7u);
    }
    // The fast path's shape, with a 2D factor: refused by the se3 reader.
    const json bad = client.Call(
        "session.update",
        {{"session", id},
         {"poses", {{{"key", 12}}}},
         {"factors",
          {{{"type", "odom"}, {"keys", {11, 12}}, {"z", {1, 0, 0}}}}}});
    EXPECT_EQ(bad["error"]["code"], -32602);
    EXPECT_EQ(bad["error"]["message"],
              "params.factors[0].type: odom measures SE(2) poses; this is an "
              "se3 session: use odom3");
    before = {
        {"estimate", client.Result("session.estimate", {{"session", id}})},
        {"marginal",
         client.Result("session.marginal", {{"session", id}, {"key", 11}})},
        {"info", client.Result("session.info", {{"session", id}})}};
    EXPECT_EQ(before["info"]["poses"], 12);
    EXPECT_EQ(before["marginal"]["covariance"].size(), 6u);
    // An se2 session beside it, on the fast path, as always.
    const json plain = client.Result("session.create",
                                     {{"model", {{"odom", {0.1, 0.1, 0.1}}}}});
    EXPECT_FALSE(plain.contains("space"));
  }  // SIGKILL
  Daemon daemon(dir_, {});
  Client client(daemon.port());
  EXPECT_EQ(client.Result("session.estimate", {{"session", "s-1"}}),
            before["estimate"]);
  EXPECT_EQ(
      client.Result("session.marginal", {{"session", "s-1"}, {"key", 11}}),
      before["marginal"]);
  EXPECT_EQ(client.Result("session.info", {{"session", "s-1"}}),
            before["info"]);
}

}  // namespace
