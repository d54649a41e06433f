// TLS on the wire against the real daemon (--tls-cert, --tls-key,
// --tls-ca): the protocol through the client library and sigmactl,
// the refusals (a wrong CA, an expired certificate, a plain client, a peer
// that never handshakes, a missing, foreign or expired client certificate)
// and the start-up errors. The CA
// and certificates are made per test with the openssl command line in the
// test's directory, never kept.
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "daemon_test_fixture.h"
#include "lib/client.h"
#include "run_command.h"
#include "sigmactl_command.h"
#include "test_daemon.h"

namespace {

using nlohmann::json;
using sigmad::client::Client;
using sigmad::client::ClientError;
using sigmad::client::TlsOptions;
using sigmad::testing::CommandResult;
using sigmad::testing::RunCommand;
using sigmad_test::Daemon;
using std::chrono::seconds;

constexpr char kToken[] = "tls-test-token";

// An EC key and a certificate signed by `ca` (a self-signed CA when `ca` is
// empty), in dir/NAME.key and dir/NAME.crt; `san` its subjectAltName; valid
// for `days` from now (-1: it expired a day before it was made).
bool MakeCertificate(const std::filesystem::path& dir, const std::string& name,
                     const std::string& ca, const std::string& san,
                     int days = 2) {
  const std::string d = dir.string() + "/";
  const std::string key_options =
      "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes ";
  std::string command;
  if (ca.empty()) {
    command = "openssl req -x509 " + key_options + "-days 2 -subj /CN=" + name +
              " -keyout " + d + name + ".key -out " + d + name + ".crt";
  } else {
    command = "openssl req " + key_options + "-subj /CN=" + name +
              (san.empty() ? "" : " -addext subjectAltName=" + san) +
              " -keyout " + d + name + ".key -out " + d + name +
              ".csr && openssl x509 -req -in " + d + name + ".csr -CA " + d +
              ca + ".crt -CAkey " + d + ca + ".key -CAcreateserial -days " +
              std::to_string(days) + " -copy_extensions copyall -out " + d +
              name + ".crt";
  }
  const CommandResult run = RunCommand(command);
  EXPECT_EQ(run.status, 0) << command << "\n" << run.out;
  return run.status == 0;
}

// Whether the peer of `fd` closes it (EOF or reset) within `limit`.
bool ClosedWithin(int fd, std::chrono::milliseconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  char byte[512];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
    if (::recv(fd, byte, sizeof byte, 0) <= 0) return true;
  }
}

class SigmadTls : public sigmad::testing::DaemonTest {
 protected:
  SigmadTls() : DaemonTest("sigmad_tls_test_") {}

  void SetUp() override {
    DaemonTest::SetUp();
    if (RunCommand("openssl version").status != 0) {
      GTEST_SKIP() << "no openssl command line to make the certificates";
    }
    ASSERT_TRUE(MakeCertificate(dir_, "ca", "", ""));
    ASSERT_TRUE(
        MakeCertificate(dir_, "server", "ca", "DNS:localhost,IP:127.0.0.1"));
    ASSERT_TRUE(MakeCertificate(dir_, "client", "ca", ""));
    ASSERT_TRUE(MakeCertificate(dir_, "other", "", ""));
    ASSERT_TRUE(MakeCertificate(dir_, "stranger", "other", ""));
    ASSERT_TRUE(MakeCertificate(dir_, "expired", "ca", "", -1));
    ASSERT_TRUE(MakeCertificate(dir_, "ip-only", "ca", "IP:127.0.0.1"));
    ASSERT_TRUE(MakeCertificate(dir_, "expired-server", "ca",
                                "DNS:localhost,IP:127.0.0.1", -1));
  }

  std::string File(const std::string& name) const {
    return (dir_ / name).string();
  }

  // The daemon's TLS flags, with --tls-ca when `mutual`.
  std::vector<std::string> TlsArgs(bool mutual = false) const {
    std::vector<std::string> args = {"--tls-cert", File("server.crt"),
                                     "--tls-key", File("server.key")};
    if (mutual) {
      args.push_back("--tls-ca");
      args.push_back(File("ca.crt"));
    }
    return args;
  }

  TlsOptions Tls(const std::string& ca = "ca.crt") const {
    TlsOptions tls;
    tls.enabled = true;
    tls.ca_file = File(ca);
    return tls;
  }

  static std::string Address(const Daemon& daemon,
                             const std::string& host = "127.0.0.1") {
    return host + ":" + std::to_string(daemon.port());
  }

  // The message of the transport error a hello through `tls` ends in.
  static std::string HelloFailure(const std::string& address,
                                  const TlsOptions& tls) {
    try {
      Client c = Client::Connect(address, std::chrono::seconds(10), tls);
      c.Hello(kToken, "tls-test");
    } catch (const ClientError& e) {
      EXPECT_TRUE(e.is_transport()) << e.what();
      return e.message();
    }
    ADD_FAILURE() << "hello through TLS succeeded";
    return "";
  }

  std::string sigmactl_env() const {
    return std::string(
               "env -u SIGMAD_ADDR -u SIGMAD_TLS -u SIGMAD_TLS_CA "
               "SIGMAD_TOKEN=") +
           kToken + " timeout 60 " + SIGMACTL_PATH;
  }
};

TEST_F(SigmadTls, TheProtocolRoundTripsThroughTheClientLibrary) {
  Daemon daemon(dir_, TlsArgs(), kToken);
  ASSERT_GT(daemon.port(), 0);
  // By IP address and by name: each is checked against the certificate.
  for (const std::string host : {"127.0.0.1", "localhost"}) {
    Client c = Client::Connect(Address(daemon, host), seconds(10), Tls());
    const json hello = c.Hello(kToken, "tls-test");
    EXPECT_EQ(hello["server"], "sigmad");
    const sigmad::Trajectory& traj = data_.trajectories[0];
    const std::string id =
        c.Call("session.create",
               {{"model", {{"odom", {0.1, 0.1, 0.1}}, {"gps", {1, 1, 0.1}}}}})
            .at("session");
    for (std::size_t t = 0; t < traj.num_steps(); ++t) {
      const json update =
          c.Call("session.update",
                 {{"session", id},
                  {"poses",
                   {{{"key", t},
                     {"gt", sigmad_test::PoseJson(traj.ground_truth[t])}}}},
                  {"factors", sigmad_test::StepFactorsJson(traj, t)}});
      EXPECT_EQ(update["estimate"].size(), 1u);
    }
    const json estimate = c.Call("session.estimate", {{"session", id}});
    EXPECT_EQ(estimate["poses"].size(), traj.num_steps());
  }
}

TEST_F(SigmadTls, SigmactlPingsWithTheFlagsAndWithTheEnvironment) {
  Daemon daemon(dir_, TlsArgs(), kToken);
  ASSERT_GT(daemon.port(), 0);
  const CommandResult flags =
      RunCommand(sigmactl_env() + " ping --addr " + Address(daemon) +
                 " --tls --tls-ca " + File("ca.crt") + " --json");
  EXPECT_EQ(flags.status, 0) << flags.out;
  EXPECT_NE(flags.out.find("\"server\":\"sigmad\""), std::string::npos)
      << flags.out;
  const std::string from_env = std::string("env -u SIGMAD_ADDR SIGMAD_TLS=1 ") +
                               "SIGMAD_TLS_CA=" + File("ca.crt") +
                               " SIGMAD_TOKEN=" + kToken + " timeout 60 " +
                               SIGMACTL_PATH;
  const CommandResult env = RunCommand(
      from_env + " ping --addr localhost:" + std::to_string(daemon.port()));
  EXPECT_EQ(env.status, 0) << env.out;
  // Without TLS: refused, and told why it may be.
  const CommandResult plain =
      RunCommand(sigmactl_env() + " ping --addr " + Address(daemon));
  EXPECT_NE(plain.status, 0);
  EXPECT_NE(plain.out.find("connect with TLS, sigmactl --tls"),
            std::string::npos)
      << plain.out;
}

TEST_F(SigmadTls, SigmactlStreamsAndLearnsWithProgressOverTls) {
  Daemon daemon(dir_, TlsArgs(), kToken);
  ASSERT_GT(daemon.port(), 0);
  const std::string data = File("train.json");
  ASSERT_EQ(
      RunCommand(std::string(SIGMACTL_PATH) +
                 " generate --preset d1 -n 2 -t 30 --seed 3 --out " + data)
          .status,
      0);
  const std::string tls = " --addr " + Address(daemon, "localhost") +
                          " --tls --tls-ca " + File("ca.crt");
  const CommandResult stream =
      RunCommand(sigmactl_env() + " stream " + data + " --tag train" + tls);
  EXPECT_EQ(stream.status, 0) << stream.out;
  // learn --follow reads the job's progress notifications over TLS.
  const CommandResult learn = RunCommand(
      sigmactl_env() + " learn --train-tag train --method fd --iterations 2 " +
      "--follow --json" + tls);
  EXPECT_EQ(learn.status, 0) << learn.out;
  const json result = sigmad::testing::LastJsonLine(learn.out);
  EXPECT_TRUE(result.is_object() && result.value("state", "") == "succeeded" &&
              result["result"].contains("model"))
      << learn.out;
  EXPECT_NE(learn.out.find("\"iteration\":1,"), std::string::npos)
      << "no progress line: " << learn.out;
  const CommandResult sessions =
      RunCommand(sigmactl_env() + " sessions --json" + tls);
  EXPECT_EQ(sessions.status, 0) << sessions.out;
  EXPECT_NE(sessions.out.find("train"), std::string::npos) << sessions.out;
}

TEST_F(SigmadTls, AWrongCaFailsWithTheReason) {
  Daemon daemon(dir_, TlsArgs(), kToken);
  ASSERT_GT(daemon.port(), 0);
  const std::string message = HelloFailure(Address(daemon), Tls("other.crt"));
  EXPECT_NE(message.find("TLS handshake with " + Address(daemon) +
                         " failed: certificate verify failed"),
            std::string::npos)
      << message;
  const CommandResult ping =
      RunCommand(sigmactl_env() + " ping --addr " + Address(daemon) +
                 " --tls --tls-ca " + File("other.crt"));
  EXPECT_NE(ping.status, 0);
  EXPECT_NE(ping.out.find("certificate verify failed"), std::string::npos)
      << ping.out;
  // Without a CA file the system's store is used, which does not hold
  // the test CA.
  TlsOptions system_store;
  system_store.enabled = true;
  EXPECT_NE(HelloFailure(Address(daemon), system_store)
                .find("certificate verify failed"),
            std::string::npos);
}

TEST_F(SigmadTls, AnExpiredServerCertificateFailsWithTheReason) {
  Daemon daemon(dir_,
                {"--tls-cert", File("expired-server.crt"), "--tls-key",
                 File("expired-server.key")},
                kToken);
  ASSERT_GT(daemon.port(), 0);
  const std::string message = HelloFailure(Address(daemon), Tls());
  EXPECT_NE(message.find("certificate verify failed: certificate has expired"),
            std::string::npos)
      << message;
}

TEST_F(SigmadTls, TheServersNameIsCheckedAgainstTheHostGiven) {
  // A certificate for 127.0.0.1 alone: good by address, not by name.
  Daemon daemon(
      dir_,
      {"--tls-cert", File("ip-only.crt"), "--tls-key", File("ip-only.key")},
      kToken);
  ASSERT_GT(daemon.port(), 0);
  Client c = Client::Connect(Address(daemon), seconds(10), Tls());
  EXPECT_EQ(c.Hello(kToken, "tls-test")["server"], "sigmad");
  const std::string message = HelloFailure(Address(daemon, "localhost"), Tls());
  EXPECT_NE(message.find("TLS handshake with localhost:" +
                         std::to_string(daemon.port()) +
                         " failed: certificate verify failed: hostname "
                         "mismatch"),
            std::string::npos)
      << message;
}

TEST_F(SigmadTls, APlainClientIsClosedAndOthersAreStillServed) {
  Daemon daemon(dir_, TlsArgs(), kToken);
  ASSERT_GT(daemon.port(), 0);
  for (int i = 0; i < 3; ++i) {
    sigmad_test::Client plain(daemon.port());
    ASSERT_TRUE(plain.connected());
    plain.SendLine(R"({"jsonrpc":"2.0","id":1,"method":"hello",)"
                   R"("params":{"protocol":1}})");
    // No line comes back: the connection is closed, nothing sent in clear.
    EXPECT_FALSE(plain.ReadLine(seconds(10)).has_value());
  }
  const std::string message = HelloFailure(Address(daemon), TlsOptions{});
  EXPECT_NE(message.find("the server closed the connection without a reply"),
            std::string::npos)
      << message;
  Client c = Client::Connect(Address(daemon), seconds(10), Tls());
  EXPECT_EQ(c.Hello(kToken, "tls-test")["server"], "sigmad");
}

TEST_F(SigmadTls, AConnectionOverTheLimitIsToldWhyInsideTls) {
  std::vector<std::string> args = TlsArgs();
  args.insert(args.end(), {"--max-connections-per-peer", "1"});
  Daemon daemon(dir_, args, kToken);
  ASSERT_GT(daemon.port(), 0);
  Client first = Client::Connect(Address(daemon), seconds(10), Tls());
  EXPECT_EQ(first.Hello(kToken, "tls-test")["server"], "sigmad");
  try {
    Client second = Client::Connect(Address(daemon), seconds(10), Tls());
    second.Hello(kToken, "tls-test");
    ADD_FAILURE() << "a second connection from 127.0.0.1 was served";
  } catch (const ClientError& e) {
    EXPECT_NE(std::string(e.what()).find("--max-connections-per-peer"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(first.Call("server.stats").contains("sessions"), true);
}

TEST_F(SigmadTls, APeerThatNeverHandshakesIsClosedAfterTheDeadline) {
  std::vector<std::string> args = TlsArgs();
  args.insert(args.end(), {"--hello-timeout-s", "1"});
  Daemon daemon(dir_, args, kToken);
  ASSERT_GT(daemon.port(), 0);
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_TRUE(sigmad_test::ConnectToLoopback(fd, daemon.port()));
  EXPECT_TRUE(ClosedWithin(fd, std::chrono::seconds(20)));
  ::close(fd);
  // A partial client hello gets no longer.
  const int partial = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_TRUE(sigmad_test::ConnectToLoopback(partial, daemon.port()));
  const char record_start[] = {0x16, 0x03, 0x01};
  ASSERT_EQ(::send(partial, record_start, sizeof record_start, MSG_NOSIGNAL),
            3);
  EXPECT_TRUE(ClosedWithin(partial, std::chrono::seconds(20)));
  ::close(partial);
  Client c = Client::Connect(Address(daemon), seconds(10), Tls());
  EXPECT_EQ(c.Hello(kToken, "tls-test")["server"], "sigmad");
}

TEST_F(SigmadTls, MutualTlsTakesOnlyACertificateTheCaSigned) {
  Daemon daemon(dir_, TlsArgs(/*mutual=*/true), kToken);
  ASSERT_GT(daemon.port(), 0);
  const std::string none = HelloFailure(Address(daemon), Tls());
  EXPECT_NE(none.find("certificate required"), std::string::npos) << none;
  TlsOptions stranger = Tls();
  stranger.cert_file = File("stranger.crt");
  stranger.key_file = File("stranger.key");
  const std::string foreign = HelloFailure(Address(daemon), stranger);
  EXPECT_NE(foreign.find("the server ended the TLS session"), std::string::npos)
      << foreign;
  TlsOptions expired = Tls();
  expired.cert_file = File("expired.crt");
  expired.key_file = File("expired.key");
  const std::string old = HelloFailure(Address(daemon), expired);
  EXPECT_NE(old.find("certificate expired"), std::string::npos) << old;
  TlsOptions client = Tls();
  client.cert_file = File("client.crt");
  client.key_file = File("client.key");
  Client c = Client::Connect(Address(daemon), seconds(10), client);
  EXPECT_EQ(c.Hello(kToken, "tls-test")["server"], "sigmad");
  const CommandResult ping =
      RunCommand(sigmactl_env() + " ping --addr " + Address(daemon) +
                 " --tls --tls-ca " + File("ca.crt") + " --tls-cert " +
                 File("client.crt") + " --tls-key " + File("client.key"));
  EXPECT_EQ(ping.status, 0) << ping.out;
}

TEST_F(SigmadTls, BadTlsFlagsStopTheDaemonAtStartNamingTheFile) {
  const std::string sigmad = std::string(SIGMAD_PATH) +
                             " --listen 127.0.0.1:0 --in-memory --tls-cert ";
  const CommandResult no_key = RunCommand(sigmad + File("server.crt"));
  EXPECT_NE(no_key.status, 0);
  EXPECT_NE(no_key.out.find("--tls-cert needs --tls-key"), std::string::npos)
      << no_key.out;
  const CommandResult key_only = RunCommand(
      std::string(SIGMAD_PATH) +
      " --listen 127.0.0.1:0 --in-memory --tls-key " + File("server.key"));
  EXPECT_NE(key_only.status, 0);
  EXPECT_NE(key_only.out.find("--tls-key needs --tls-cert"), std::string::npos)
      << key_only.out;
  const CommandResult ca_only = RunCommand(
      std::string(SIGMAD_PATH) +
      " --listen 127.0.0.1:0 --in-memory --tls-client-ca " + File("ca.crt"));
  EXPECT_NE(ca_only.status, 0);
  EXPECT_NE(ca_only.out.find("--tls-ca needs --tls-cert and --tls-key"),
            std::string::npos)
      << ca_only.out;
  const CommandResult missing = RunCommand(sigmad + File("missing.crt") +
                                           " --tls-key " + File("server.key"));
  EXPECT_NE(missing.status, 0);
  EXPECT_NE(missing.out.find("cannot read --tls-cert " + File("missing.crt")),
            std::string::npos)
      << missing.out;
  const CommandResult mismatch = RunCommand(sigmad + File("server.crt") +
                                            " --tls-key " + File("client.key"));
  EXPECT_NE(mismatch.status, 0);
  EXPECT_NE(mismatch.out.find("is not the key of the certificate"),
            std::string::npos)
      << mismatch.out;
}

TEST_F(SigmadTls, SigmactlSaysWhatItsTlsFlagsNeed) {
  const CommandResult no_tls = RunCommand(
      sigmactl_env() + " ping --addr 127.0.0.1:1 --tls-ca " + File("ca.crt"));
  EXPECT_NE(no_tls.status, 0);
  EXPECT_NE(no_tls.out.find("--tls-ca, --tls-cert and --tls-key need --tls "
                            "(or SIGMAD_TLS=1)"),
            std::string::npos)
      << no_tls.out;
  const CommandResult no_key =
      RunCommand(sigmactl_env() + " ping --addr 127.0.0.1:1 --tls --tls-cert " +
                 File("client.crt"));
  EXPECT_NE(no_key.status, 0);
  EXPECT_NE(no_key.out.find("--tls-cert needs --tls-key"), std::string::npos)
      << no_key.out;
  const CommandResult own_daemon =
      RunCommand(sigmactl_env() + " load --tls --steps 2 --sessions 1");
  EXPECT_NE(own_daemon.status, 0);
  EXPECT_NE(own_daemon.out.find("--tls needs --addr"), std::string::npos)
      << own_daemon.out;
  const CommandResult missing_ca =
      RunCommand(sigmactl_env() + " ping --addr 127.0.0.1:1 --tls --tls-ca " +
                 File("missing.crt"));
  EXPECT_NE(missing_ca.status, 0);
  EXPECT_NE(
      missing_ca.out.find("cannot read the TLS CA file " + File("missing.crt")),
      std::string::npos)
      << missing_ca.out;
}

}  // namespace
