// A sigmad child process on an ephemeral loopback port, for `sigmactl load`
// without --addr: started with --port-file in a temporary directory (which
// also holds its data directory and log), stopped with SIGTERM.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

namespace sigmad::cli {

// The `sigmad` beside the running executable (/proc/self/exe).
std::string SigmadBesideSelf();

// Reads the port a daemon wrote to its port file: a number, or host:port.
// 0 if the text holds no complete port yet.
int ParsePortFile(const std::string& text);

class DaemonProcess {
 public:
  // Starts `path` listening on 127.0.0.1:0 and waits up to `timeout` for
  // its port file. Throws IoError (with the end of its log) if it cannot
  // start, exits or does not write the file in time.
  static DaemonProcess Start(const std::string& path,
                             std::chrono::milliseconds timeout);

  DaemonProcess(DaemonProcess&& other) noexcept;
  DaemonProcess& operator=(DaemonProcess&&) = delete;
  ~DaemonProcess();  // Stop(5 s) if still running; removes the directory

  // "127.0.0.1:port"
  const std::string& address() const { return address_; }
  pid_t pid() const { return pid_; }
  // SIGTERM, then waits up to `timeout` (SIGKILL after it). Returns the exit
  // status (128 + signal if killed), -1 if not running.
  int Stop(std::chrono::milliseconds timeout);
  // The last `bytes` of the daemon's log.
  std::string LogTail(std::size_t bytes = 2000) const;

 private:
  DaemonProcess(pid_t pid, std::filesystem::path dir)
      : pid_(pid), dir_(std::move(dir)) {}

  pid_t pid_ = -1;
  std::filesystem::path dir_;
  std::string address_;
};

}  // namespace sigmad::cli
