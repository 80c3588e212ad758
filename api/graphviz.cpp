#include "api/graphviz.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <optional>
#include <vector>

namespace verbd::api {

namespace {

std::optional<std::string> find_dot() {
  const char* path = std::getenv("PATH");
  std::string p = path != nullptr ? path : "/usr/local/bin:/usr/bin:/bin";
  std::size_t pos = 0;
  while (pos <= p.size()) {
    auto colon = p.find(':', pos);
    if (colon == std::string::npos) colon = p.size();
    std::string dir = p.substr(pos, colon - pos);
    if (!dir.empty()) {
      std::string candidate = dir + "/dot";
      if (access(candidate.c_str(), X_OK) == 0) return candidate;
    }
    pos = colon + 1;
  }
  return std::nullopt;
}

// In the child between fork and exec: closes every descriptor above stderr.
// The server's sockets (the listener, every client connection) and files
// are not all close-on-exec (cpp-httplib does not set it), and `dot` must
// hold none of them: it could keep a client's connection open past its
// response, or read what it should not. Only async-signal-safe calls here.
void close_inherited_fds() {
#ifdef SYS_close_range
  if (syscall(SYS_close_range, 3U, ~0U, 0U) == 0) return;
#endif
  rlimit lim{};
  int top = 65536;
  if (getrlimit(RLIMIT_NOFILE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY) {
    top = static_cast<int>(std::min<rlim_t>(lim.rlim_cur, rlim_t{1} << 20));
  }
  for (int fd = 3; fd < top; ++fd) close(fd);
}

}  // namespace

Result<std::string> render_svg(const std::string& dot, std::chrono::milliseconds timeout) {
  const auto exe = find_dot();
  if (!exe) {
    return Error{ErrorCode::kNotFound,
                 "SVG needs Graphviz `dot`, which is not installed on the server; ask for format=dot", "format"};
  }
  int in[2], out[2];
  if (pipe2(in, O_CLOEXEC) != 0) {
    return Error{ErrorCode::kInternal, "cannot start graphviz"};
  }
  if (pipe2(out, O_CLOEXEC) != 0) {
    close(in[0]);
    close(in[1]);
    return Error{ErrorCode::kInternal, "cannot start graphviz"};
  }
  const pid_t pid = fork();
  if (pid == 0) {
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    dup2(in[0], STDIN_FILENO);
    dup2(out[1], STDOUT_FILENO);
    const int devnull = open("/dev/null", O_WRONLY);
    if (devnull >= 0) dup2(devnull, STDERR_FILENO);
    close_inherited_fds();
    char arg0[] = "dot";
    char arg1[] = "-Tsvg";
    char* argv[] = {arg0, arg1, nullptr};
    execv(exe->c_str(), argv);
    _exit(127);
  }
  close(in[0]);
  close(out[1]);
  if (pid < 0) {
    close(in[1]);
    close(out[0]);
    return Error{ErrorCode::kInternal, "cannot start graphviz"};
  }
  fcntl(in[1], F_SETFL, O_NONBLOCK);
  fcntl(out[0], F_SETFL, O_NONBLOCK);
  std::string svg;
  std::size_t written = 0;
  int to_child = in[1];
  if (dot.empty()) {
    close(to_child);
    to_child = -1;
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  bool timed_out = false;
  constexpr std::size_t kMaxSvg = std::size_t{64} << 20;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      break;
    }
    pollfd fds[2] = {{out[0], POLLIN, 0}, {to_child, POLLOUT, 0}};
    const int n = poll(fds, to_child >= 0 ? 2 : 1, static_cast<int>(left.count()));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;
    if (to_child >= 0 && (fds[1].revents & (POLLOUT | POLLERR | POLLHUP))) {
      const ssize_t w = write(to_child, dot.data() + written, dot.size() - written);
      if (w > 0) written += static_cast<std::size_t>(w);
      if (w < 0 && errno != EAGAIN) written = dot.size();
      if (written >= dot.size()) {
        close(to_child);
        to_child = -1;
      }
    }
    if (fds[0].revents & (POLLIN | POLLHUP | POLLERR)) {
      char buf[65536];
      const ssize_t r = read(out[0], buf, sizeof buf);
      if (r > 0) {
        svg.append(buf, static_cast<std::size_t>(r));
        if (svg.size() > kMaxSvg) break;
      } else if (r == 0 || errno != EAGAIN) {
        break;  // end of output
      }
    }
  }
  if (to_child >= 0) close(to_child);
  close(out[0]);
  if (timed_out) kill(pid, SIGKILL);
  int status = 0;
  // The child is done or killed: its output ended.
  if (!timed_out) {
    const auto wait_until = std::chrono::steady_clock::now() + timeout;
    while (waitpid(pid, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > wait_until) {
        kill(pid, SIGKILL);
        timed_out = true;
        waitpid(pid, &status, 0);
        break;
      }
      usleep(1000);
    }
  } else {
    waitpid(pid, &status, 0);
  }
  if (timed_out) {
    return Error{ErrorCode::kUnavailable,
                 "Graphviz did not finish within " + std::to_string(timeout.count()) +
                     " ms; ask for format=dot and render it yourself",
                 "format"};
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || svg.empty() || svg.size() > kMaxSvg) {
    return Error{ErrorCode::kInternal, "Graphviz failed to render the machine"};
  }
  return svg;
}

}  // namespace verbd::api
