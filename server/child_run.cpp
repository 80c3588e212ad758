#include "server/child_run.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <exception>

namespace verbd::cli {

namespace {

// Writes all of `data`; false on error.
bool write_all(int fd, const std::string& data) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("signal ") + strsignal(WTERMSIG(status));
  return "status " + std::to_string(status);
}

}  // namespace

ChildOutcome run_in_child(const std::function<std::string()>& body, double limit_seconds) {
  ChildOutcome out;
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    out.why = std::string("pipe: ") + std::strerror(errno);
    return out;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid < 0) {
    out.why = std::string("fork: ") + std::strerror(errno);
    ::close(fds[0]);
    ::close(fds[1]);
    return out;
  }
  if (pid == 0) {
    ::close(fds[0]);
    int code = 0;
    try {
      code = write_all(fds[1], body()) ? 0 : 3;
    } catch (const std::exception& e) {
      const std::string what = e.what();
      (void)!::write(STDERR_FILENO, what.data(), what.size());
      code = 4;
    } catch (...) {
      code = 4;
    }
    ::close(fds[1]);
    _exit(code);
  }
  ::close(fds[1]);
  bool timed_out = false;
  char buf[1 << 16];
  for (;;) {
    int wait_ms = -1;
    if (limit_seconds > 0) {
      const double left =
          limit_seconds - std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (left <= 0) {
        timed_out = true;
        ::kill(pid, SIGKILL);
        break;
      }
      wait_ms = static_cast<int>(left * 1000) + 1;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int r = ::poll(&p, 1, wait_ms);
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) continue;  // the limit is checked at the top
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    out.output.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  rusage usage{};
  while (::wait4(pid, &status, 0, &usage) < 0 && errno == EINTR) {
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.peak_rss_bytes = static_cast<std::int64_t>(usage.ru_maxrss) * 1024;  // kilobytes on Linux
  if (timed_out) {
    out.status = ChildOutcome::Status::kTimedOut;
    out.output.clear();
    out.why = "did not finish in " + std::to_string(static_cast<long long>(limit_seconds)) + " s";
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    out.status = ChildOutcome::Status::kOk;
  } else {
    out.status = ChildOutcome::Status::kFailed;
    out.why = describe_status(status);
  }
  return out;
}

}  // namespace verbd::cli
