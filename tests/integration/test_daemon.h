// Test harness for the real daemon: a sigmad child process on an ephemeral
// loopback port (SIGKILLed when the object dies) and a blocking NDJSON
// client over a plain socket. Every wait has a deadline.
#pragma once

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "sigmad/data/trajectory.h"
#include "sigmad/graph/factor_type.h"

namespace sigmad_test {

using nlohmann::json;
using Clock = std::chrono::steady_clock;
using std::chrono::seconds;

// [x, y, θ] as the protocol writes a pose.
inline json PoseJson(const sigmad::SE2& p) { return {p.x(), p.y(), p.theta()}; }

// The factors of step t of `traj` as session.update takes them (the
// session's model gives their sigmas).
inline json StepFactorsJson(const sigmad::Trajectory& traj, std::size_t t) {
  json factors = json::array();
  for (const sigmad::Factor& f : traj.StepFactors(t)) {
    json keys = json::array();
    for (int k = 0; k < f.arity(); ++k) keys.push_back(f.keys[k]);
    factors.push_back({{"type", std::string(FactorTypeName(f.type))},
                       {"keys", keys},
                       {"z", PoseJson(f.z)}});
  }
  return factors;
}

// Connects the TCP socket `fd` to 127.0.0.1:port; false if that fails.
inline bool ConnectToLoopback(int fd, int port) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  return fd >= 0 &&
         ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
}

// One sigmad process; SIGKILLed in the destructor if still running.
class Daemon {
 public:
  Daemon(const std::filesystem::path& dir, std::vector<std::string> args,
         const std::string& token = "")
      : port_file_(dir / "port") {
    std::filesystem::remove(port_file_);
    args.insert(args.begin(),
                {SIGMAD_PATH, "--listen", "127.0.0.1:0", "--port-file",
                 port_file_.string(), "--data-dir", (dir / "data").string(),
                 "--compute-threads", "2", "--log-level", "warn"});
    pid_ = ::fork();
    if (pid_ == 0) {
      if (token.empty()) {
        ::unsetenv("SIGMAD_TOKEN");
      } else {
        ::setenv("SIGMAD_TOKEN", token.c_str(), 1);
      }
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    const auto deadline = Clock::now() + seconds(20);
    while (Clock::now() < deadline) {
      std::ifstream in(port_file_);
      int port = 0;
      if (in >> port && port > 0) {
        port_ = port;
        break;
      }
      // A daemon that exited (bad flags, say) writes no port: stop waiting.
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  ~Daemon() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  int port() const { return port_; }
  void Signal(int signal) { ::kill(pid_, signal); }
  // The exit status, or nullopt if it did not exit within `timeout`
  // (-1 for a death by signal).
  std::optional<int> Wait(Clock::duration timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return std::nullopt;
  }

 private:
  std::filesystem::path port_file_;
  pid_t pid_ = -1;
  int port_ = 0;
  bool exited_ = false;
};

// A blocking NDJSON client with deadlines.
class Client {
 public:
  explicit Client(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    connected_ = ConnectToLoopback(fd_, port);
  }
  ~Client() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool connected() const { return connected_; }
  void ShutdownWrite() { ::shutdown(fd_, SHUT_WR); }

  void SendLine(const std::string& line) {
    const std::string data = line + "\n";
    std::size_t sent = 0;
    while (sent < data.size()) {
      const ssize_t n =
          ::send(fd_, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return;
      sent += static_cast<std::size_t>(n);
    }
  }

  // The next line; nullopt on EOF, error or timeout.
  std::optional<std::string> ReadLine(Clock::duration timeout = seconds(30)) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      const std::size_t nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - Clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) {
        return std::nullopt;
      }
      char chunk[65536];
      const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
      if (n <= 0) return std::nullopt;
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  // Sends a request and returns its response; notifications read meanwhile
  // are kept in notifications(). A null json on timeout or EOF.
  json Call(const std::string& method, const json& params = json::object(),
            Clock::duration timeout = seconds(60)) {
    const int id = next_id_++;
    SendLine(json{
        {"jsonrpc", "2.0"}, {"id", id}, {"method", method}, {"params", params}}
                 .dump());
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      std::optional<std::string> line = ReadLine(deadline - Clock::now());
      if (!line) return nullptr;
      json message = json::parse(*line);
      if (message.is_object() && message.contains("id") &&
          message["id"] == id) {
        return message;
      }
      notifications_.push_back(std::move(message));
    }
    return nullptr;
  }
  // The result of a call that must succeed.
  json Result(const std::string& method, const json& params = json::object(),
              Clock::duration timeout = seconds(60)) {
    json response = Call(method, params, timeout);
    EXPECT_TRUE(response.is_object() && response.contains("result"))
        << method << " → " << response.dump();
    return response.is_object() && response.contains("result")
               ? response["result"]
               : json();
  }
  // The error code of a call that must fail.
  int ErrorCode(const std::string& method, const json& params) {
    json response = Call(method, params);
    if (!response.is_object() || !response.contains("error")) {
      ADD_FAILURE() << method << " did not fail: " << response.dump();
      return 0;
    }
    EXPECT_TRUE(response["error"]["message"].is_string());
    return response["error"]["code"].get<int>();
  }
  std::vector<json>& notifications() { return notifications_; }

 private:
  int fd_ = -1;
  bool connected_ = false;
  int next_id_ = 1;
  std::string buffer_;
  std::vector<json> notifications_;
};

}  // namespace sigmad_test
