// GuardedServer: the daemon's HTTP transport, a cpp-httplib 0.11.4 Server
// that runs each connection's keep-alive loop itself (over RequestStream,
// server/request_stream.h) instead of the library's, so that what the
// library leaves unbounded is bounded before any route runs:
// - request deadline, header and body caps, and no reuse of a connection
//   whose body was not read (RequestStream);
// - `Range` is dropped before routing: no response is ever cut into ranges
//   (cpp-httplib honours thousands of ranges, multiplying the body);
// - at most `max_connections` connections are served, one pool thread each;
//   a connection past that is answered 503 with Retry-After and closed
//   instead of waiting in an unbounded queue;
// - the listening and the accepted sockets are close-on-exec, so a child
//   process (Graphviz `dot`) inherits none; the listen backlog is widened
//   from the library's 5.
// - every answer the transport writes itself (408, 414, 431, the 400 and 413
//   of a body's framing, the 503 of the connection cap) goes to the refusal
//   sink (set_refusal_sink), for the request log and /metrics.
// Routes, handlers and the rest of the Server interface are cpp-httplib's.
// Threading: as httplib::Server (listen_after_bind() on one thread, stop()
// from another). Errors: bind() returns -1; a connection's failures close it.
#pragma once

#include <httplib.h>

#include <string>

#include "server/edge_limits.h"
#include "server/request_stream.h"

namespace verbd::server {

class GuardedServer : public httplib::Server {
 public:
  explicit GuardedServer(EdgeLimits limits);

  // Binds host:port (port 0: any free port); the bound port, or -1.
  int bind(const std::string& host, int port);
  // Where the transport's own refusals are reported; set before serving.
  void set_refusal_sink(RefusalSink sink) { on_refusal_ = std::move(sink); }

  // Serves one already-connected socket on the calling thread, as an
  // accepted connection is served, until it ends; closes it. For in-process
  // clients that must see exactly what a TCP client sees (the HTTP fuzz
  // harness feeds it one end of a socketpair); needs no bind or listen.
  void serve_connection(socket_t sock);

 private:
  bool process_and_close_socket(socket_t sock) override;
  // The keep-alive loop of one connection; ends early once `listening` is -1.
  void serve(socket_t sock, const std::atomic<socket_t>& listening);

  EdgeLimits limits_;
  RefusalSink on_refusal_;
};

}  // namespace verbd::server
