#include "server/request_stream.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <cstring>
#include <nlohmann/json.hpp>

#include "api/ids.h"
#include "api/input.h"
#include "api/problem.h"

namespace verbd::server {

namespace {

bool iequals_prefix(const char* data, std::size_t n, std::string_view lower) {
  if (n < lower.size()) return false;
  for (std::size_t i = 0; i < lower.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(data[i])) != lower[i]) return false;
  }
  return true;
}

// Rounded up: a poll that returns early would look like a plain read timeout.
int poll_ms(std::chrono::steady_clock::duration d) {
  const auto ms = std::chrono::ceil<std::chrono::milliseconds>(d).count();
  return static_cast<int>(std::clamp<std::int64_t>(ms, 0, 3'600'000));
}

void ip_and_port(const sockaddr_storage& addr, std::string& ip, int& port) {
  char text[INET6_ADDRSTRLEN] = {0};
  if (addr.ss_family == AF_INET) {
    const auto* a = reinterpret_cast<const sockaddr_in*>(&addr);
    inet_ntop(AF_INET, &a->sin_addr, text, sizeof text);
    port = ntohs(a->sin_port);
  } else if (addr.ss_family == AF_INET6) {
    const auto* a = reinterpret_cast<const sockaddr_in6*>(&addr);
    inet_ntop(AF_INET6, &a->sin6_addr, text, sizeof text);
    port = ntohs(a->sin6_port);
  }
  ip = text;
}

// The request id a refusal repeats: the client's X-Request-ID when the API
// would take it as one.
std::string request_id_of(const httplib::Request& req) {
  const auto id = req.get_header_value("X-Request-ID");
  return api::input::valid_token(id, 128) ? id : std::string();
}

}  // namespace

RequestStream::RequestStream(int sock, const EdgeLimits& limits, const RefusalSink& on_refusal)
    : sock_(sock), limits_(limits), on_refusal_(on_refusal) {}

bool RequestStream::wait_for_request(const std::atomic<int>& listening) {
  if (buffer_off_ < buffer_len_) return true;  // a pipelined request is already here
  if (peer_closed_) return false;
  const auto end = Clock::now() + limits_.idle_timeout;
  // Short slices, so that a stopping server does not wait out idle connections.
  while (listening.load() != -1) {
    const auto left = end - Clock::now();
    if (left <= Clock::duration::zero()) return false;
    pollfd p{sock_, POLLIN, 0};
    const int r = ::poll(&p, 1, std::min(poll_ms(left), 100));
    if (r < 0 && errno != EINTR) return false;
    if (r > 0) return (p.revents & (POLLIN | POLLHUP | POLLERR)) != 0;
  }
  return false;
}

void RequestStream::begin_request() {
  phase_ = Phase::kHead;
  deadline_ = Clock::now() + limits_.request_timeout;
  deadline_passed_ = false;
  head_bytes_ = 0;
  head_lines_ = 0;
  body_allowed_ = 0;
  body_read_ = 0;
  body_refused_ = false;
  body_framed_ = false;
  response_started_ = false;
  close_after_ = false;
  method_.clear();
  path_.clear();
  request_id_.clear();
}

bool RequestStream::headers_parsed(const httplib::Request& req) {
  phase_ = Phase::kBody;
  method_ = req.method;
  path_ = req.path;
  request_id_ = request_id_of(req);
  const bool takes_body = req.method == "POST" || req.method == "PUT" || req.method == "PATCH";
  const auto lengths = req.headers.count("Content-Length");
  // Any Transfer-Encoding frames a body (cpp-httplib reads `Chunked` in any case).
  const bool framed = req.has_header("Transfer-Encoding");
  std::uint64_t length = 0;
  bool malformed = lengths > 1;
  if (lengths == 1) {
    const auto v = req.get_header_value("Content-Length");
    malformed = v.empty() || v.size() > 19 || v.find_first_not_of("0123456789") != std::string::npos;
    if (!malformed) length = std::stoull(v);
  }
  body_framed_ = framed;
  // A refused body is never read: the answer is written here, and the
  // connection ends with it, the body unread.
  auto refuse = [&](int status, const char* type, const std::string& detail) {
    body_allowed_ = 0;
    body_refused_ = true;
    write_refusal(status, type, detail);
    return false;
  };
  if (malformed) {
    return refuse(400, "invalid-content-length",
                  lengths > 1 ? "the request has more than one Content-Length" : "Content-Length is not a number");
  }
  if (framed && lengths > 0) {
    return refuse(400, "conflicting-framing", "the request has both Content-Length and Transfer-Encoding");
  }
  if ((framed || length > 0) && !takes_body) {
    return refuse(400, "body-not-allowed", req.method + " requests take no body");
  }
  if (length > limits_.max_body_bytes) {
    return refuse(413, "body-too-large", "the request body is " + std::to_string(length) + " bytes; at most " +
                                             std::to_string(limits_.max_body_bytes) +
                                             " are accepted (--max-body-bytes)");
  }
  if (framed) {
    // The chunk-size lines and trailers are counted too: an allowance of
    // 1/32 on top covers chunks of 256 bytes or more. The decoded body is
    // held to --max-body-bytes by the API's content reader. Where a chunked
    // body ends is cpp-httplib's business, so the connection is not reused.
    body_allowed_ = limits_.max_body_bytes + limits_.max_body_bytes / 32 + 4096;
    close_after_ = true;
  } else {
    body_allowed_ = length;
  }
  return true;
}

bool RequestStream::reusable() const {
  return !failed_ && !close_after_ && !peer_closed_ && phase_ == Phase::kBody && body_read_ == body_allowed_;
}

bool RequestStream::input_left_unread() const {
  return failed_ || body_refused_ || phase_ == Phase::kHead || (!body_framed_ && body_read_ < body_allowed_);
}

bool RequestStream::fill() {
  buffer_off_ = 0;
  buffer_len_ = 0;
  if (peer_closed_ || failed_) return false;
  const auto now = Clock::now();
  if (now >= deadline_) {
    deadline_passed_ = true;
    return false;
  }
  const bool waits_for_deadline = deadline_ - now <= limits_.io_timeout;
  const auto wait = waits_for_deadline ? deadline_ - now : Clock::duration(limits_.io_timeout);
  pollfd p{sock_, POLLIN, 0};
  int r;
  do {
    r = ::poll(&p, 1, poll_ms(wait));
  } while (r < 0 && errno == EINTR);
  if (r == 0) {
    deadline_passed_ = waits_for_deadline;
    return false;
  }
  if (r < 0) return false;
  ssize_t n;
  do {
    n = ::recv(sock_, buffer_, sizeof buffer_, 0);
  } while (n < 0 && errno == EINTR);
  if (n <= 0) {
    peer_closed_ = true;
    return false;
  }
  buffer_len_ = static_cast<std::size_t>(n);
  return true;
}

bool RequestStream::admit_head(const char* data, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    ++head_bytes_;
    if (head_lines_ == 0 && head_bytes_ > limits_.max_request_line_bytes) {
      write_refusal(414, "request-line-too-long",
                    "the request line is longer than " + std::to_string(limits_.max_request_line_bytes) + " bytes");
      return false;
    }
    if (head_bytes_ > limits_.max_header_bytes) {
      write_refusal(431, "headers-too-large",
                    "the request line and headers are larger than " + std::to_string(limits_.max_header_bytes) +
                        " bytes (--max-header-bytes)");
      return false;
    }
    if (data[i] == '\n' && ++head_lines_ > limits_.max_header_count + 2) {  // + request line and blank line
      write_refusal(431, "too-many-headers",
                    "the request has more than " + std::to_string(limits_.max_header_count) +
                        " header lines (--max-header-count)");
      return false;
    }
  }
  return true;
}

ssize_t RequestStream::read(char* ptr, std::size_t size) {
  if (failed_ || size == 0) return failed_ ? -1 : 0;
  if (phase_ == Phase::kBody) {
    if (body_read_ >= body_allowed_) return -1;
    size = static_cast<std::size_t>(std::min<std::uint64_t>(size, body_allowed_ - body_read_));
  }
  if (buffer_off_ == buffer_len_ && !fill()) {
    if (deadline_passed_ && phase_ == Phase::kHead && !response_started_) {
      write_refusal(408, "request-timeout",
                    "the request did not arrive within " + std::to_string(limits_.request_timeout.count()) +
                        " ms (--request-timeout-seconds)");
    }
    return -1;
  }
  const std::size_t n = std::min(size, buffer_len_ - buffer_off_);
  const char* data = buffer_ + buffer_off_;
  if (phase_ == Phase::kHead && !admit_head(data, n)) return -1;
  std::memcpy(ptr, data, n);
  buffer_off_ += n;
  if (phase_ == Phase::kBody) body_read_ += n;
  return static_cast<ssize_t>(n);
}

void RequestStream::watch_response(const char* data, std::size_t n) {
  if (response_started_ || n < 12 || std::memcmp(data, "HTTP/1.", 7) != 0) return;
  if (data[9] == '1') return;  // 100 Continue: the real response follows
  response_started_ = true;
  // cpp-httplib writes the status line and all headers in one write.
  const std::string_view head(data, n);
  const auto end = std::min(head.find("\r\n\r\n"), n);
  for (std::size_t at = head.find("\r\n"); at < end; at = head.find("\r\n", at + 2)) {
    const char* line = data + at + 2;
    const std::size_t left = n - at - 2;
    if (iequals_prefix(line, left, "connection:")) {
      const auto stop = std::min(head.find("\r\n", at + 2), n);
      std::string value(data + at + 2 + 11, data + stop);
      std::transform(value.begin(), value.end(), value.begin(), [](unsigned char c) { return std::tolower(c); });
      if (value.find("close") != std::string::npos) close_after_ = true;
    }
  }
}

ssize_t RequestStream::write(const char* ptr, std::size_t size) {
  if (failed_) return -1;  // this stream has answered already (write_refusal)
  watch_response(ptr, size);
  std::size_t off = 0;
  while (off < size) {
    if (!is_writable()) return -1;
    const auto n = ::send(sock_, ptr + off, size - off, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return -1;
    off += static_cast<std::size_t>(n);
  }
  return static_cast<ssize_t>(size);
}

void RequestStream::write_refusal(int status, const std::string& type, const std::string& detail,
                                  const std::string& retry_after) {
  failed_ = true;
  close_after_ = true;
  if (response_started_) return;
  response_started_ = true;
  // Like every other answer, a refusal names its request: the client's id,
  // else a new one (also before the headers were read), and the path once
  // the request line was.
  if (request_id_.empty()) request_id_ = api::random_hex_id();
  if (on_refusal_) {
    api::Refusal r{status, type, detail, "", request_id_, method_, path_};
    int port = 0;
    get_remote_ip_and_port(r.remote, port);
    try {
      on_refusal_(r);
    } catch (...) {
      // A report that failed (the log) must not keep the answer from the client.
    }
  }
  const auto body = api::problem_body(api::Problem{status, type, detail, ""}, path_, request_id_);
  std::string out = "HTTP/1.1 " + std::to_string(status) + " " + api::status_title(status) +
                    "\r\nContent-Type: application/problem+json\r\nContent-Length: " + std::to_string(body.size()) +
                    "\r\nConnection: close\r\n";
  if (!retry_after.empty()) out += "Retry-After: " + retry_after + "\r\n";
  out += "X-Request-ID: " + request_id_ + "\r\n";
  out += "\r\n" + body;
  std::size_t off = 0;
  while (off < out.size()) {
    const auto n = ::send(sock_, out.data() + off, out.size() - off, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n <= 0) break;  // a refusal never waits for a slow reader
    off += static_cast<std::size_t>(n);
  }
}

bool RequestStream::is_readable() const {
  if (buffer_off_ < buffer_len_) return true;
  pollfd p{sock_, POLLIN, 0};
  return ::poll(&p, 1, poll_ms(limits_.io_timeout)) > 0;
}

bool RequestStream::is_writable() const {
  pollfd p{sock_, POLLOUT, 0};
  return ::poll(&p, 1, poll_ms(limits_.io_timeout)) > 0 && (p.revents & (POLLERR | POLLHUP)) == 0;
}

void RequestStream::get_remote_ip_and_port(std::string& ip, int& port) const {
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  if (::getpeername(sock_, reinterpret_cast<sockaddr*>(&addr), &len) == 0) ip_and_port(addr, ip, port);
}

void RequestStream::get_local_ip_and_port(std::string& ip, int& port) const {
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  if (::getsockname(sock_, reinterpret_cast<sockaddr*>(&addr), &len) == 0) ip_and_port(addr, ip, port);
}

}  // namespace verbd::server
