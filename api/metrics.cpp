#include "api/metrics.h"

#include <unistd.h>

#include <cstdio>
#include <fstream>

namespace verbd::api {

namespace {

// The method label: a request line that never parsed brings any bytes as its
// "method", and each would become a series of its own, written unescaped
// (issue #17, finding 5). Only the methods of RFC 9110 (and HTTP/2's PRI)
// are labels; anything else counts as "other".
std::string method_label(const std::string& method) {
  static const char* const kMethods[] = {"GET",     "HEAD",  "POST",    "PUT", "PATCH", "DELETE",
                                         "OPTIONS", "TRACE", "CONNECT", "PRI"};
  for (const char* m : kMethods)
    if (method == m) return method;
  return "other";
}

// A label value in the text format: backslash, quote and line feed escaped.
std::string escaped(const std::string& v) {
  std::string out;
  out.reserve(v.size());
  for (char c : v) {
    if (c == '\\') out += "\\\\";
    else if (c == '"') out += "\\\"";
    else if (c == '\n') out += "\\n";
    else out += c;
  }
  return out;
}

}  // namespace

void Metrics::observe(const std::string& route, const std::string& method, int status, double seconds) {
  total_.fetch_add(1, std::memory_order_relaxed);
  std::lock_guard lock(mu_);
  ++requests_[{route, method_label(method), status}];
  auto& h = latency_[route];
  ++h.count;
  h.sum += seconds;
  for (std::size_t i = 0; i < kBuckets.size(); ++i)
    if (seconds <= kBuckets[i]) ++h.buckets[i];
}

void Metrics::refused(std::string_view reason) {
  std::size_t i = 0;
  while (i + 1 < kRefusalReasons.size() && kRefusalReasons[i] != reason) ++i;
  refusals_[i].fetch_add(1, std::memory_order_relaxed);
}

void Metrics::render(std::string& out) const {
  // Every reason, zero or not: the series exist from the start.
  out += "# HELP verbd_http_refusals_total Requests the HTTP transport answered itself, before routing, by reason.\n";
  out += "# TYPE verbd_http_refusals_total counter\n";
  for (std::size_t i = 0; i < kRefusalReasons.size(); ++i) {
    out += "verbd_http_refusals_total{reason=\"" + std::string(kRefusalReasons[i]) + "\"} " +
           std::to_string(refusals_[i].load(std::memory_order_relaxed)) + "\n";
  }
  std::lock_guard lock(mu_);
  out += "# HELP verbd_http_requests_total HTTP requests by route template, method and status.\n";
  out += "# TYPE verbd_http_requests_total counter\n";
  for (const auto& [k, n] : requests_) {
    out += "verbd_http_requests_total{route=\"" + escaped(std::get<0>(k)) + "\",method=\"" + std::get<1>(k) +
           "\",status=\"" + std::to_string(std::get<2>(k)) + "\"} " + std::to_string(n) + "\n";
  }
  out += "# HELP verbd_http_request_duration_seconds Time from routing to the response, by route template.\n";
  out += "# TYPE verbd_http_request_duration_seconds histogram\n";
  for (const auto& [route, h] : latency_) {
    append_histogram(out, "verbd_http_request_duration_seconds", "route=\"" + escaped(route) + "\"", kBuckets, h.buckets,
                     h.count, h.sum);
  }
}

void append_histogram(std::string& out, const std::string& name, const std::string& labels,
                      std::span<const double> bounds, std::span<const std::uint64_t> cumulative,
                      std::uint64_t count, double sum) {
  const std::string first = labels.empty() ? "" : labels + ",";
  const std::string only = labels.empty() ? "" : "{" + labels + "}";
  char buf[64];
  for (std::size_t i = 0; i < bounds.size() && i < cumulative.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%g", bounds[i]);
    out += name + "_bucket{" + first + "le=\"" + buf + "\"} " + std::to_string(cumulative[i]) + "\n";
  }
  out += name + "_bucket{" + first + "le=\"+Inf\"} " + std::to_string(count) + "\n";
  std::snprintf(buf, sizeof buf, "%.9g", sum);
  out += name + "_sum" + only + " " + buf + "\n";
  out += name + "_count" + only + " " + std::to_string(count) + "\n";
}

std::uint64_t resident_bytes() {
  std::ifstream f("/proc/self/statm");
  std::uint64_t size = 0, resident = 0;
  if (!(f >> size >> resident)) return 0;
  return resident * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
}

}  // namespace verbd::api
