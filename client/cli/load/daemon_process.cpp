#include "cli/load/daemon_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>
#include <thread>

#include "sigmad/error.h"

namespace sigmad::cli {
namespace {

std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

// The arguments of a daemon on an ephemeral loopback port.
std::vector<std::string> DaemonArguments(const std::string& path,
                                         const std::filesystem::path& dir) {
  return {path,
          "--listen",
          "127.0.0.1:0",
          "--port-file",
          (dir / "port").string(),
          "--data-dir",
          (dir / "data").string()};
}

}  // namespace

std::string SigmadBesideSelf() {
  std::error_code error;
  const std::filesystem::path self =
      std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) return "sigmad";
  return (self.parent_path() / "sigmad").string();
}

int ParsePortFile(const std::string& text) {
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return 0;
  const std::size_t last = text.find_last_not_of(" \t\r\n");
  std::string port = text.substr(first, last + 1 - first);
  const std::size_t colon = port.rfind(':');
  if (colon != std::string::npos) port = port.substr(colon + 1);
  if (port.empty() || port.size() > 5 ||
      port.find_first_not_of("0123456789") != std::string::npos) {
    return 0;
  }
  const int value = std::stoi(port);
  return value >= 1 && value <= 65535 ? value : 0;
}

DaemonProcess DaemonProcess::Start(const std::string& path,
                                   std::chrono::milliseconds timeout) {
  if (::access(path.c_str(), X_OK) != 0) {
    throw IoError("cannot run sigmad at '" + path +
                  "': " + std::strerror(errno) +
                  " (build it, give --sigmad PATH, or --addr of a running "
                  "daemon)");
  }
  char pattern[] = "/tmp/sigmactl-load-XXXXXX";
  if (::mkdtemp(pattern) == nullptr) {
    throw IoError(std::string("cannot make a temporary directory: ") +
                  std::strerror(errno));
  }
  const std::filesystem::path dir(pattern);
  const std::vector<std::string> args = DaemonArguments(path, dir);
  const std::string log = (dir / "sigmad.log").string();
  std::vector<char*> argv;
  for (const std::string& a : args)
    argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);

  const pid_t pid = ::fork();
  if (pid < 0) {
    std::filesystem::remove_all(dir);
    throw IoError(std::string("fork failed: ") + std::strerror(errno));
  }
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::close(fd);
    }
    const int null = ::open("/dev/null", O_RDONLY);
    if (null >= 0) ::dup2(null, 0);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  DaemonProcess daemon(pid, dir);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const int port = ParsePortFile(ReadAll(dir / "port"));
    if (port > 0) {
      daemon.address_ = "127.0.0.1:" + std::to_string(port);
      return daemon;
    }
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      daemon.pid_ = -1;
      throw IoError("sigmad exited with status " +
                    std::to_string(WIFEXITED(status) ? WEXITSTATUS(status)
                                                     : 128 + WTERMSIG(status)) +
                    " before listening:\n" + daemon.LogTail());
    }
    if (std::chrono::steady_clock::now() > deadline) {
      const std::string tail = daemon.LogTail();
      daemon.Stop(std::chrono::seconds(2));
      throw IoError("sigmad wrote no port file within " +
                    std::to_string(timeout.count()) + " ms:\n" + tail);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

DaemonProcess::DaemonProcess(DaemonProcess&& other) noexcept
    : pid_(other.pid_),
      dir_(std::move(other.dir_)),
      address_(std::move(other.address_)) {
  other.pid_ = -1;
  other.dir_.clear();
}

DaemonProcess::~DaemonProcess() {
  Stop(std::chrono::seconds(5));
  if (!dir_.empty()) {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
}

int DaemonProcess::Stop(std::chrono::milliseconds timeout) {
  if (pid_ <= 0) return -1;
  ::kill(pid_, SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  for (;;) {
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_ || (r < 0 && errno != EINTR)) break;
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  pid_ = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string DaemonProcess::LogTail(std::size_t bytes) const {
  const std::string log = ReadAll(dir_ / "sigmad.log");
  return log.size() > bytes ? log.substr(log.size() - bytes) : log;
}

}  // namespace sigmad::cli
