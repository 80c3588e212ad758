// Refusal: what the HTTP transport (server/http_server.h) reports when it
// answers a request itself, before any route runs: a 408, 414, 431, a 400 or
// 413 for the framing of the body, or the 503 of a connection past the cap.
// The Api logs each one and counts it under a fixed set of reasons
// (Api::record_refusal), so what the edge refuses shows in the request log
// and in /metrics like any other answer.
// A plain value, built and passed on the refusing connection's thread.
#pragma once

#include <array>
#include <string>
#include <string_view>

namespace verbd::api {

struct Refusal {
  int status = 0;
  std::string reason;      // one of kRefusalReasons (the problem type slug)
  std::string detail;      // the problem document's detail
  std::string remote;      // the client's address
  std::string request_id;  // its X-Request-ID when the headers were read and it gave a valid one, else a new one
  std::string method;      // empty when the request line was not read
  std::string path;
};

// The label values of verbd_http_refusals_total{reason}: every reason the
// transport refuses for. Anything else is counted as "other".
inline constexpr std::array<std::string_view, 10> kRefusalReasons = {
    "request-timeout",        "request-line-too-long", "headers-too-large", "too-many-headers",
    "too-many-connections",   "invalid-content-length", "conflicting-framing", "body-not-allowed",
    "body-too-large",         "other"};

}  // namespace verbd::api
