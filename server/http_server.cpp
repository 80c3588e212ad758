#include "server/http_server.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "server/request_stream.h"

namespace verbd::server {

namespace {

// Whether the connection handed to process_and_close_socket is to be
// refused; set by ConnectionPool around the call, on the accepting thread.
thread_local bool tl_refuse = false;

// The pool cpp-httplib hands accepted connections to. Unlike
// httplib::ThreadPool its queue never outgrows its threads: a connection
// that would have to wait is refused at once, on the accepting thread (a
// 503 of a few hundred bytes, written without waiting, and the socket
// closed), so accepted sockets never pile up behind busy threads.
class ConnectionPool : public httplib::TaskQueue {
 public:
  explicit ConnectionPool(std::size_t threads) {
    for (std::size_t i = 0; i < threads; ++i) workers_.emplace_back([this] { work(); });
  }

  void enqueue(std::function<void()> fn) override {
    {
      std::lock_guard lock(mutex_);
      if (jobs_.size() + busy_ < workers_.size()) {
        jobs_.push_back(std::move(fn));
        cond_.notify_one();
        return;
      }
    }
    tl_refuse = true;
    run(fn);
    tl_refuse = false;
  }

  void shutdown() override {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    cond_.notify_all();
    for (auto& t : workers_) t.join();
  }

 private:
  static void run(const std::function<void()>& fn) {
    try {
      fn();
    } catch (...) {
      // A connection's failure must not end the thread; the socket is closed by then.
    }
  }

  void work() {
    for (;;) {
      std::function<void()> fn;
      {
        std::unique_lock lock(mutex_);
        cond_.wait(lock, [&] { return !jobs_.empty() || stopping_; });
        if (jobs_.empty()) return;
        fn = std::move(jobs_.front());
        jobs_.pop_front();
        ++busy_;
      }
      run(fn);
      std::lock_guard lock(mutex_);
      --busy_;
    }
  }

  std::mutex mutex_;
  std::condition_variable cond_;
  std::deque<std::function<void()>> jobs_;
  std::size_t busy_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

// Thrown from cpp-httplib's setup_request hook when the transport answered a
// request's framing itself: it leaves process_request before routing (the
// hook runs outside the library's exception handler), so no route, handler
// or API middleware ever sees the request.
struct Refused {};

// Closes a connection so that the client reads what was written: half-close,
// then read and drop what the client still sends for a moment (closing with
// unread data makes the kernel send a reset, which can discard our answer
// on the client's side before it is read).
void linger_close(int sock, std::chrono::milliseconds linger) {
  ::shutdown(sock, SHUT_WR);
  const auto end = std::chrono::steady_clock::now() + linger;
  char scratch[16384];
  std::size_t dropped = 0;
  while (dropped < (std::size_t{1} << 20)) {
    // What has arrived already is dropped without waiting; then, while
    // time is left, what still comes.
    const auto n = ::recv(sock, scratch, sizeof scratch, MSG_DONTWAIT);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) break;
    if (n > 0) {
      dropped += static_cast<std::size_t>(n);
      continue;
    }
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()).count();
    pollfd p{sock, POLLIN, 0};
    if (left <= 0 || ::poll(&p, 1, static_cast<int>(left)) <= 0) break;
  }
  ::close(sock);
}

}  // namespace

GuardedServer::GuardedServer(EdgeLimits limits) : limits_(limits) {
  const auto threads = static_cast<std::size_t>(limits_.max_connections);
  new_task_queue = [threads] { return new ConnectionPool(threads); };
  keep_alive_max_count_ = limits_.keep_alive_max_count;
  // Only for the Keep-Alive header cpp-httplib writes; RequestStream keeps the time.
  keep_alive_timeout_sec_ = std::max<time_t>(1, std::chrono::duration_cast<std::chrono::seconds>(limits_.idle_timeout).count());
}

int GuardedServer::bind(const std::string& host, int port) {
  if (port == 0) {
    port = bind_to_any_port(host);
    if (port < 0) return -1;
  } else if (!bind_to_port(host, port)) {
    return -1;
  }
  const int sock = svr_sock_;
  fcntl(sock, F_SETFD, fcntl(sock, F_GETFD) | FD_CLOEXEC);
  // Listening again only resizes the backlog: room for a burst of connects
  // while the accepting thread hands them out or refuses them.
  ::listen(sock, 1024);
  return port;
}

bool GuardedServer::process_and_close_socket(socket_t sock) {
  // Accepted sockets do not inherit close-on-exec; the window until here is
  // closed for `dot` by its launcher, which closes every descriptor it does not need.
  fcntl(sock, F_SETFD, fcntl(sock, F_GETFD) | FD_CLOEXEC);
  if (tl_refuse) {
    RequestStream stream(sock, limits_, on_refusal_);
    stream.write_refusal(503, "too-many-connections",
                         "the server is serving " + std::to_string(limits_.max_connections) +
                             " connections, its limit (--http-threads plus --max-event-connections); retry later",
                         "1");
    linger_close(sock, std::chrono::milliseconds(0));  // the accepting thread never waits
    return false;
  }
  serve(sock, svr_sock_);
  return true;
}

void GuardedServer::serve_connection(socket_t sock) {
  static const std::atomic<socket_t> kAlwaysServing{0};
  serve(sock, kAlwaysServing);
}

void GuardedServer::serve(socket_t sock, const std::atomic<socket_t>& listening) {
  RequestStream stream(sock, limits_, on_refusal_);
  bool linger = false;
  for (std::size_t left = keep_alive_max_count_; left > 0; --left) {
    if (!stream.wait_for_request(listening)) break;
    stream.begin_request();
    bool client_closes = false;
    bool ok = false;
    try {
      ok = process_request(stream, left == 1, client_closes, [&stream](httplib::Request& req) {
        // No range is ever applied: a response is sent whole (RFC 9110 lets a
        // server ignore Range), however many ranges a client asks for.
        req.ranges.clear();
        req.headers.erase("Range");
        if (!stream.headers_parsed(req)) throw Refused{};
      });
    } catch (const Refused&) {
      ok = false;
    } catch (...) {
      // The hook runs outside cpp-httplib's handler: whatever it throws ends
      // this connection here, where the socket is still closed below.
      ok = false;
    }
    linger = stream.input_left_unread();
    if (!ok || client_closes || !stream.reusable()) break;
  }
  if (linger) {  // a refused or unread body: let the client read the answer first
    linger_close(sock, std::chrono::milliseconds(500));
  } else {
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
  }
}

}  // namespace verbd::server
