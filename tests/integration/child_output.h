// Runs a shell command with its stdout and stderr kept apart, stderr on a
// pipe or on a pseudo-terminal: for the tests of what sigmactl writes where
// (JSON alone on stdout, messages on stderr, progress bars and colours only
// on a terminal). Every run has a deadline.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <string>

namespace sigmad::testing {

struct ChildOutput {
  int status = -1;  // exit status; -1 when it did not exit normally
  std::string out;  // stdout
  std::string err;  // stderr
};

namespace child_output_internal {

inline ChildOutput Run(const std::string& command, bool terminal_stderr,
                       int columns, std::chrono::seconds timeout) {
  ChildOutput result;
  int out_pipe[2];
  if (::pipe(out_pipe) != 0) return result;
  int err_read = -1, err_write = -1;
  if (terminal_stderr) {
    winsize size{};
    size.ws_col = static_cast<unsigned short>(columns);
    size.ws_row = 24;
    if (::openpty(&err_read, &err_write, nullptr, nullptr, &size) != 0) {
      return result;
    }
  } else {
    int err_pipe[2];
    if (::pipe(err_pipe) != 0) return result;
    err_read = err_pipe[0];
    err_write = err_pipe[1];
  }
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);
    const int null = ::open("/dev/null", O_RDONLY);
    ::dup2(null, 0);
    ::dup2(out_pipe[1], 1);
    ::dup2(err_write, 2);
    ::close(out_pipe[0]);
    ::close(out_pipe[1]);
    ::close(err_read);
    ::close(err_write);
    ::execl("/bin/sh", "sh", "-c", command.c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // as the child does, whichever runs first
  ::close(out_pipe[1]);
  ::close(err_write);
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_read, POLLIN, 0}};
  std::string* sinks[2] = {&result.out, &result.err};
  int open = 2;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  bool killed = false;
  while (open > 0) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      ::kill(-pid, SIGKILL);
      killed = true;
      break;
    }
    if (::poll(fds, 2, static_cast<int>(left.count())) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || fds[i].revents == 0) continue;
      char buffer[4096];
      const ssize_t n = ::read(fds[i].fd, buffer, sizeof buffer);
      if (n > 0) {
        sinks[i]->append(buffer, static_cast<std::size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        // EOF; a terminal whose last writer closed reads EIO.
        ::close(fds[i].fd);
        fds[i].fd = -1;
        --open;
      }
    }
  }
  for (const pollfd& p : fds) {
    if (p.fd >= 0) ::close(p.fd);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  result.status = !killed && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

}  // namespace child_output_internal

// `command` under /bin/sh, stdout and stderr on separate pipes.
inline ChildOutput RunSplit(
    const std::string& command,
    std::chrono::seconds timeout = std::chrono::seconds(120)) {
  return child_output_internal::Run(command, false, 0, timeout);
}

// `command` under /bin/sh with stdout on a pipe and stderr on a
// pseudo-terminal `columns` wide (the terminal turns "\n" into "\r\n").
inline ChildOutput RunWithTerminalStderr(
    const std::string& command, int columns = 100,
    std::chrono::seconds timeout = std::chrono::seconds(120)) {
  return child_output_internal::Run(command, true, columns, timeout);
}

}  // namespace sigmad::testing
