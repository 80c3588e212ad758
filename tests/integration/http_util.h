// Small HTTP helpers for the integration tests: JSON requests through
// cpp-httplib's client, raw-socket requests for what the client cannot send
// (endless chunked bodies, half-sent requests), and problem+json checks.
// Stateless functions; each call uses its own connection or the given client.
#pragma once

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

namespace verbd::testing {

using nlohmann::json;

struct Answer {
  int status = 0;  // 0: no response (connection error)
  json body;
  std::string content_type;
  httplib::Headers headers;
};

inline Answer to_answer(const httplib::Result& r) {
  Answer a;
  if (!r) return a;
  a.status = r->status;
  a.content_type = r->get_header_value("Content-Type");
  a.headers = r->headers;
  a.body = json::parse(r->body, nullptr, false);
  if (a.body.is_discarded()) a.body = r->body;
  return a;
}

inline Answer get(httplib::Client& c, const std::string& path, const httplib::Headers& h = {}) {
  return to_answer(c.Get(path, h));
}
inline Answer del(httplib::Client& c, const std::string& path, const httplib::Headers& h = {}) {
  return to_answer(c.Delete(path, h));
}
inline Answer post(httplib::Client& c, const std::string& path, const json& body, const httplib::Headers& h = {}) {
  return to_answer(c.Post(path, h, body.dump(), "application/json"));
}
inline Answer post_raw(httplib::Client& c, const std::string& path, const std::string& body,
                       const std::string& type, const httplib::Headers& h = {}) {
  return to_answer(c.Post(path, h, body, type));
}
inline Answer put(httplib::Client& c, const std::string& path, const json& body, const httplib::Headers& h = {}) {
  return to_answer(c.Put(path, h, body.dump(), "application/json"));
}

// Polls GET `path` every 20 ms until a 200 answer satisfies `done`; fails
// the test after `seconds` and returns the last answer.
inline json wait_for(httplib::Client& c, const std::string& path, const std::function<bool(const json&)>& done,
                     int seconds = 60) {
  json last;
  for (int i = 0; i < seconds * 50; ++i) {
    auto a = get(c, path);
    last = a.body;
    if (a.status == 200 && done(a.body)) return a.body;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ADD_FAILURE() << "timed out; last: " << last.dump();
  return last;
}

// Polls GET `path` every 20 ms until it answers `status`; fails the test
// after `seconds` and returns the last answer. For effects that follow a
// job's stored outcome rather than precede it (a finished log's eviction).
inline Answer wait_for_status(httplib::Client& c, const std::string& path, int status, int seconds = 30) {
  Answer a;
  for (int i = 0; i < seconds * 50; ++i) {
    a = get(c, path);
    if (a.status == status) return a;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ADD_FAILURE() << "timed out waiting for " << status << " from " << path << "; last: " << a.status << " "
                << a.body.dump();
  return a;
}

// Expects an RFC 9457 problem with this status (and field, when given).
inline void expect_problem(const Answer& a, int status, const std::string& field = "") {
  EXPECT_EQ(a.status, status) << a.body.dump();
  EXPECT_EQ(a.content_type, "application/problem+json");
  ASSERT_TRUE(a.body.is_object()) << a.body.dump();
  EXPECT_EQ(a.body.value("status", 0), status);
  EXPECT_TRUE(a.body.contains("type") && a.body.contains("title") && a.body.contains("detail")) << a.body.dump();
  if (!field.empty()) {
    EXPECT_EQ(a.body.value("field", std::string()), field) << a.body.dump();
  }
}

// A raw TCP connection to 127.0.0.1:port.
class RawConnection {
 public:
  explicit RawConnection(int port) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
  }
  ~RawConnection() { if (fd_ >= 0) close(fd_); }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;

  bool connected() const { return connected_; }
  // False when the peer closed or reset the connection.
  bool send_all(const std::string& data) {
    std::size_t off = 0;
    while (off < data.size()) {
      const auto n = ::send(fd_, data.data() + off, data.size() - off, MSG_NOSIGNAL);
      if (n <= 0) return false;
      off += static_cast<std::size_t>(n);
    }
    return true;
  }
  bool readable(int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    return ::poll(&p, 1, timeout_ms) > 0;
  }
  // Reads until the headers and Content-Length bytes of body arrived (or EOF).
  std::string read_response(int timeout_ms = 10000) {
    std::string out;
    char buf[65536];
    while (readable(timeout_ms)) {
      const auto n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) break;
      out.append(buf, static_cast<std::size_t>(n));
      const auto end = out.find("\r\n\r\n");
      if (end == std::string::npos) continue;
      auto cl = out.find("Content-Length: ");
      if (cl == std::string::npos || cl > end) break;
      const auto len = std::stoul(out.substr(cl + 16));
      if (out.size() >= end + 4 + len) break;
    }
    return out;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

// Resident memory of a process in MiB (VmRSS of /proc/<pid>/status); -1
// when unreadable.
inline double rss_mib(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return -1;
}

// Writes an API key file (`scope name secret` lines) into `dir`; its path.
inline std::string write_key_file(const std::string& dir, const std::string& lines) {
  const std::string path = dir + "/keys";
  std::ofstream(path) << lines;
  return path;
}

// What flood() sent and the answer it read (empty when none).
struct Flood {
  std::size_t sent = 0;
  std::string answer;
};
// On a new connection: `head`, then `filler` again and again until `total`
// bytes went out, the server answered or it stopped reading.
inline Flood flood(int port, const std::string& head, const std::string& filler, std::size_t total) {
  RawConnection conn(port);
  Flood f;
  if (!conn.connected() || !conn.send_all(head)) return f;
  f.sent = head.size();
  while (f.sent < total && !conn.readable(0)) {
    if (!conn.send_all(filler)) break;
    f.sent += filler.size();
  }
  f.answer = conn.read_response(5000);
  return f;
}

// The states of a go-like trace: `n` approach steps by `agent` to `place`,
// then the contact.
inline json go_states(const std::string& agent, const std::string& place, int n) {
  json states = json::array();
  states.push_back(json::array({"InFrontOf(" + agent + "," + place + ")"}));
  for (int i = 0; i < n; ++i)
    states.push_back(json::array({"InFrontOf(" + agent + "," + place + ")", "DistanceDecreased(" + agent + "," + place + ")"}));
  states.push_back(json::array({"Collision(" + agent + "," + place + ")"}));
  return states;
}

// Creates the verb go(agent, place) and teaches it three go demonstrations
// by r2 to home (lengths 1-3); false (with a test failure) when one fails.
// `path` with ?wait=30s: a write that answers once the verb's models
// include it (training runs off the request path), for tests that upload or
// label and then need the model.
inline std::string waiting(const std::string& path) {
  return path + (path.find('?') == std::string::npos ? "?" : "&") + "wait=30s";
}

inline bool teach_go(httplib::Client& c) {
  const auto v = post(c, "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}});
  EXPECT_EQ(v.status, 201) << v.body.dump();
  if (v.status != 201) return false;
  for (int n = 1; n <= 3; ++n) {
    auto d = post(c, waiting("/v1/verbs/go/demonstrations"),
                  {{"label", "success"}, {"binding", {{"agent", "r2"}, {"place", "home"}}},
                   {"trace", {{"states", go_states("r2", "home", n)}}}});
    EXPECT_EQ(d.status, 201) << d.body.dump();
    EXPECT_FALSE(d.body["training"].value("pending", true)) << d.body.dump();
    if (d.status != 201) return false;
  }
  return true;
}

inline int status_of(const std::string& raw) {
  if (raw.size() < 12 || raw.compare(0, 5, "HTTP/") != 0) return 0;
  return std::stoi(raw.substr(9, 3));
}
inline json body_of(const std::string& raw) {
  const auto end = raw.find("\r\n\r\n");
  if (end == std::string::npos) return json();
  return json::parse(raw.substr(end + 4), nullptr, false);
}

}  // namespace verbd::testing
