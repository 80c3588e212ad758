// RequestStream: the httplib::Stream GuardedServer hands cpp-httplib for one
// accepted socket. cpp-httplib 0.11.4 reads requests through it, so this is
// where the limits the library lacks are enforced, byte by byte, before
// anything is buffered:
// - the whole request (line, headers, body) must arrive by a deadline, so a
//   client trickling bytes cannot hold its thread for long;
// - the request line and the header block are capped in bytes and lines:
//   past a cap the stream answers 414/431 itself and fails the read;
// - body reads stop at the declared Content-Length, at --max-body-bytes
//   (plus framing) for chunked bodies, and at zero for requests whose body is
//   refused (a method that takes none, both Content-Length and
//   Transfer-Encoding, a malformed length, a length past the limit): such
//   a request is answered here (400 or 413) and never routed; this is the
//   one place these framing rules are checked;
// - it watches the response header it writes: a response with
//   `Connection: close`, or a request whose body was not read to its end, or
//   any chunked request, ends the connection, so an unread body is never
//   parsed as the next request.
// Every answer the stream writes itself (write_refusal) is reported to the
// refusal sink it was given, once, on the connection's thread.
// One instance per connection, used by one thread; not copyable. Socket
// errors are reported to cpp-httplib as failed reads and writes (-1).
#pragma once

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "api/refusal.h"
#include "server/edge_limits.h"

namespace verbd::server {

// Receives the refusals a stream answers itself; may be empty.
using RefusalSink = std::function<void(const api::Refusal&)>;

class RequestStream : public httplib::Stream {
 public:
  RequestStream(int sock, const EdgeLimits& limits, const RefusalSink& on_refusal);
  RequestStream(const RequestStream&) = delete;
  RequestStream& operator=(const RequestStream&) = delete;

  // Waits up to the idle timeout for the next request's first byte; false
  // when the peer closed, the wait timed out or `listening` became invalid
  // (the server is stopping).
  bool wait_for_request(const std::atomic<int>& listening);
  // Starts a request: its deadline runs from now.
  void begin_request();
  // cpp-httplib parsed the request line and headers (its setup_request
  // hook): from here reads are body reads, within what `req` declares.
  // False when the framing of the body is refused: the stream has answered
  // 400 or 413 itself, and the request must not be routed.
  bool headers_parsed(const httplib::Request& req);
  // Whether the connection may carry another request after this one.
  bool reusable() const;
  // Whether bytes the client sent for this request may be left unread (a
  // refused body, a head cut short): the connection then closes lingering.
  bool input_left_unread() const;

  // Writes a complete problem+json response with `Connection: close` (for
  // refusals made before cpp-httplib has a request to answer).
  void write_refusal(int status, const std::string& type, const std::string& detail,
                     const std::string& retry_after = "");

  bool is_readable() const override;
  bool is_writable() const override;
  ssize_t read(char* ptr, std::size_t size) override;
  ssize_t write(const char* ptr, std::size_t size) override;
  void get_remote_ip_and_port(std::string& ip, int& port) const override;
  void get_local_ip_and_port(std::string& ip, int& port) const override;
  int socket() const override { return sock_; }

 private:
  enum class Phase { kHead, kBody };
  using Clock = std::chrono::steady_clock;

  // Fills the buffer; false on end, error or a passed deadline.
  bool fill();
  // Counts head bytes handed to cpp-httplib; false (after answering) when a cap is passed.
  bool admit_head(const char* data, std::size_t n);
  void watch_response(const char* data, std::size_t n);

  int sock_;
  const EdgeLimits& limits_;
  const RefusalSink& on_refusal_;
  // What the refusal report says of the request, once its head is parsed.
  std::string method_, path_, request_id_;
  char buffer_[4096];
  std::size_t buffer_off_ = 0;
  std::size_t buffer_len_ = 0;
  bool peer_closed_ = false;

  Phase phase_ = Phase::kHead;
  Clock::time_point deadline_{};
  bool deadline_passed_ = false;
  std::size_t head_bytes_ = 0;
  std::size_t head_lines_ = 0;
  bool failed_ = false;          // a limit refused the request
  std::uint64_t body_allowed_ = 0;
  std::uint64_t body_read_ = 0;
  bool body_refused_ = false;
  bool body_framed_ = false;  // Transfer-Encoding: where it ends is cpp-httplib's business
  bool response_started_ = false;
  bool close_after_ = false;
};

}  // namespace verbd::server
