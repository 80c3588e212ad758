// EdgeLimits: what one HTTP connection may cost the daemon before a route
// runs: how long a request may take to arrive, how many bytes its request
// line, headers and body may be, and how many connections are served at once.
// Filled from `verbd serve` flags (server/serve_config.h); a plain value, read
// by GuardedServer (server/http_server.h) and RequestStream
// (server/request_stream.h).
#pragma once

#include <chrono>
#include <cstddef>

namespace verbd::server {

struct EdgeLimits {
  // Request line, headers and body must all arrive within this time after
  // the request's first byte, however slowly they trickle (--request-timeout-seconds).
  std::chrono::milliseconds request_timeout{30'000};
  // How long an idle keep-alive connection waits for its next request.
  std::chrono::milliseconds idle_timeout{1'000};
  // How long one read or write may wait for the peer.
  std::chrono::milliseconds io_timeout{10'000};
  // Request line plus header lines, in bytes and in lines (431 past them).
  std::size_t max_header_bytes = std::size_t{64} << 10;
  std::size_t max_header_count = 100;
  // The longest request line (414 past it); cpp-httplib refuses longer
  // request targets itself, but only after reading all of them.
  std::size_t max_request_line_bytes = 8192;
  // Body bytes a request may send (the framing of chunked bodies comes on
  // top, see RequestStream).
  std::size_t max_body_bytes = std::size_t{16} << 20;
  // Connections served at once; each holds one thread for its life. Past
  // it a new connection is answered 503 at once and closed.
  int max_connections = 516;  // the defaults of --http-threads plus --max-event-connections
  // Requests one connection may send before it is closed.
  std::size_t keep_alive_max_count = 1000;
};

}  // namespace verbd::server
