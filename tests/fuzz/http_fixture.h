// The HTTP fuzz fixture (http_fuzz.cpp, ndjson_fuzz.cpp): raw request bytes
// go through verbd's own transport (server::GuardedServer and its
// RequestStream: deadlines, header caps, body framing) and then verbd's real
// router, middleware and handlers (Api::install) on a SqliteStore in a
// temporary file, with API keys on: exactly what a TCP client reaches. Each
// input is one connection: one end of a socketpair is served synchronously
// (GuardedServer::serve_connection) while a helper thread writes the input
// to the other end, shuts its write side and drains the replies. Up to
// kMaxRequests pipelined requests per input run as on one keep-alive
// connection, so request smuggling after a refusal is reached.
//
// Stream ids are random; "/v1/streams/$" in an input becomes the path of a
// stream the fixture created when it (re)started. The database grows with
// what the inputs create, which would slow every later upload; the fixture
// starts over (new file, new Api, new stream) every kResetEvery inputs.
// Bounded: an input is cut at kMaxInput bytes, and the helper closes its end
// kEventStreamGrace after an event stream (SSE) starts, or after kMaxConnection
// in any case, so a held-open response ends too.
//
// Harness-local; not thread-safe (libFuzzer runs one input at a time). The
// objects live for the whole process (reachable, so not reported as leaks).
#pragma once

#include <httplib.h>
#include <stdlib.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include <poll.h>
#include <sys/socket.h>

#include "api/api.h"
#include "server/http_server.h"
#include "storage/sqlite_store.h"

namespace verbd::fuzz {

// The secrets of the fixture's keys (a dictionary entry and the seeds carry
// the write one, so the fuzzer gets past authentication).
inline constexpr const char* kWriteSecret = "fuzz-write-secret-0123456789";
inline constexpr const char* kReadSecret = "fuzz-read-secret-0123456789";

// The client side of one input's connection, on its own thread: writes the
// input, shuts the write side, reads what the server answers until it closes
// (all echoed to stderr with VERBD_FUZZ_ECHO set) and keeps its start.
class ConnectionPeer {
 public:
  static constexpr std::size_t kKeptResponse = std::size_t{64} << 10;
  static constexpr auto kEventStreamGrace = std::chrono::milliseconds(50);
  static constexpr auto kMaxConnection = std::chrono::seconds(2);

  ConnectionPeer(int sock, std::string input) : sock_(sock), input_(std::move(input)) {
    thread_ = std::thread([this] { talk(); });
  }
  ConnectionPeer(const ConnectionPeer&) = delete;
  ConnectionPeer& operator=(const ConnectionPeer&) = delete;
  // The start of everything the server wrote; waits for the connection to end.
  std::string finish() {
    thread_.join();
    ::close(sock_);
    return std::move(response_);
  }

 private:
  void talk() {
    using Clock = std::chrono::steady_clock;
    const auto start = Clock::now();
    auto end = start + kMaxConnection;
    std::size_t sent = 0;
    bool write_open = true;
    char buf[16384];
    for (;;) {
      if (write_open && sent == input_.size()) {
        ::shutdown(sock_, SHUT_WR);
        write_open = false;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count();
      if (left <= 0) break;
      pollfd p{sock_, static_cast<short>(POLLIN | (write_open ? POLLOUT : 0)), 0};
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) continue;
      if (p.revents & POLLIN) {
        const auto n = ::recv(sock_, buf, sizeof buf, 0);
        if (n <= 0) break;  // the server closed the connection
        if (echo_) std::fwrite(buf, 1, static_cast<std::size_t>(n), stderr);
        const std::string_view got(buf, static_cast<std::size_t>(n));
        if (response_.size() < kKeptResponse) response_.append(got.substr(0, kKeptResponse - response_.size()));
        if (got.find("text/event-stream") != std::string_view::npos) end = std::min(end, Clock::now() + kEventStreamGrace);
      } else if (write_open && (p.revents & POLLOUT)) {
        const auto n = ::send(sock_, input_.data() + sent, input_.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n > 0) sent += static_cast<std::size_t>(n);
        else if (errno != EAGAIN && errno != EINTR) write_open = false;  // the server stopped reading
      } else if (p.revents & (POLLHUP | POLLERR)) {
        break;
      }
    }
    ::shutdown(sock_, SHUT_RDWR);  // ends a response still being written (an event stream)
  }

  const int sock_;
  const std::string input_;
  std::string response_;
  const bool echo_ = std::getenv("VERBD_FUZZ_ECHO") != nullptr;
  std::thread thread_;
};

// Serves `input` as one connection to `server`; the start of its replies.
inline std::string serve_input(server::GuardedServer& server, std::string input) {
  int pair[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, pair) != 0) std::abort();
  ConnectionPeer peer(pair[1], std::move(input));
  server.serve_connection(pair[0]);  // closes pair[0]
  return peer.finish();
}

class HttpFixture {
 public:
  static constexpr int kMaxRequests = 8;
  static constexpr int kResetEvery = 2000;
  static constexpr std::size_t kMaxInput = std::size_t{2} << 20;

  void run(const std::uint8_t* data, std::size_t size) {
    if (!server_ || ++inputs_ % kResetEvery == 0) reset();
    std::string input(reinterpret_cast<const char*>(data), std::min(size, kMaxInput));
    static const std::string kPlaceholder = "/v1/streams/$";
    for (auto at = input.find(kPlaceholder); at != std::string::npos; at = input.find(kPlaceholder, at + 1)) {
      input.replace(at, kPlaceholder.size(), stream_path_);
    }
    serve_input(*server_, std::move(input));
  }

 private:
  void reset() {
    server_.reset();
    api_.reset();
    store_.reset();
    if (dir_.empty()) {
      // tmpfs when there is one: every write ends in an fsync.
      const bool shm = std::filesystem::is_directory("/dev/shm");
      std::string tmpl = shm ? "/dev/shm/verbd-fuzz-XXXXXX" : "/tmp/verbd-fuzz-XXXXXX";
      if (!mkdtemp(tmpl.data())) std::abort();
      dir_ = tmpl;
      static const std::string* const kRemoveAtExit = new std::string(dir_);
      std::atexit([] { std::filesystem::remove_all(*kRemoveAtExit); });
    }
    const std::string db = dir_ + "/fuzz.db";
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
    auto opened = storage::SqliteStore::open({db, 5000});
    if (!opened) {
      std::fprintf(stderr, "http fixture: cannot open %s: %s\n", db.c_str(), opened.error().message.c_str());
      std::abort();
    }
    store_ = std::move(opened).value();
    api::ApiOptions options;
    options.max_body_bytes = std::size_t{1} << 20;
    auto keys = api::ApiKeys::parse(std::string("write fuzz-writer ") + kWriteSecret + "\nread fuzz-reader " +
                                        kReadSecret + "\n",
                                    "fuzz.keys");
    if (!keys) std::abort();
    options.keys = std::move(keys).value();
    options.graphviz_timeout = std::chrono::milliseconds(1000);
    api_ = std::make_unique<api::Api>(*store_, std::move(options));
    server::EdgeLimits limits;
    limits.max_body_bytes = std::size_t{1} << 20;
    limits.keep_alive_max_count = kMaxRequests;
    // The peer has sent everything before the server waits: no wait is long.
    limits.request_timeout = std::chrono::milliseconds(2000);
    limits.io_timeout = std::chrono::milliseconds(1000);
    server_ = std::make_unique<server::GuardedServer>(limits);
    server_->set_refusal_sink([api = api_.get()](const api::Refusal& r) { api->record_refusal(r); });
    api_->install(*server_);
    stream_path_ = create_stream();
  }

  // A verb, one demonstration and a live stream of it: the stream's path.
  std::string create_stream() {
    const std::string auth = std::string("Authorization: Bearer ") + kWriteSecret + "\r\n";
    auto post = [&](const std::string& path, const std::string& body) {
      return "POST " + path + " HTTP/1.1\r\nHost: fuzz\r\n" + auth +
             "Content-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
    };
    serve_input(*server_, post("/v1/verbs", R"({"name": "fuzz-stream", "roles": ["agent", "place"]})"));
    serve_input(*server_, post("/v1/verbs/fuzz-stream/demonstrations",
                               R"j({"source": "teacher", "label": "success", "binding": {"agent": "person", )j"
                               R"j("place": "place"}, "trace": {"states": [["InFrontOf(person,place)"], )j"
                               R"j(["InFrontOf(person,place)", "DistanceDecreased(person,place)"], )j"
                               R"j(["Collision(person,place)"]]}})j"));
    const auto response = serve_input(
        *server_, post("/v1/streams", R"({"verbs": ["fuzz-stream"], "binding": {"agent": "r2", "place": "dock"}})"));
    static const std::string kLocation = "Location: /v1/streams/";
    const auto at = response.find(kLocation);
    if (at == std::string::npos) return "/v1/streams/none";
    const auto begin = at + kLocation.size() - std::string("/v1/streams/").size();
    const auto end = response.find("\r\n", begin);
    return response.substr(begin, end - begin);
  }

  std::string dir_;
  std::unique_ptr<storage::SqliteStore> store_;
  std::unique_ptr<api::Api> api_;
  std::unique_ptr<server::GuardedServer> server_;
  std::string stream_path_ = "/v1/streams/none";
  int inputs_ = 0;
};

inline HttpFixture& http_fixture() {
  static HttpFixture* fixture = new HttpFixture();
  return *fixture;
}

}  // namespace verbd::fuzz
