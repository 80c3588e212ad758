// Metrics: request counters and latency histograms by route, and the
// transport's refusals by reason (a fixed set), rendered in the
// Prometheus text format (version 0.0.4) for GET /metrics. Routes are the
// route templates ("/v1/verbs/{verb}"), never raw paths, so the number of
// series stays bounded.
//
// Thread-safe: observe() and render() may run concurrently.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <tuple>

#include "api/refusal.h"

namespace verbd::api {

class Metrics {
 public:
  static constexpr std::array<double, 12> kBuckets = {0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025,
                                                      0.05,   0.1,   0.25,   0.5,   1.0,  5.0};

  void observe(const std::string& route, const std::string& method, int status, double seconds);
  // A transport refusal (api/refusal.h); a reason outside kRefusalReasons counts as "other".
  void refused(std::string_view reason);
  // Appends the request metrics to `out`.
  void render(std::string& out) const;
  // Requests observed since start.
  std::uint64_t total() const { return total_.load(std::memory_order_relaxed); }

 private:
  struct Histogram {
    std::array<std::uint64_t, kBuckets.size()> buckets{};
    std::uint64_t count = 0;
    double sum = 0;
  };
  mutable std::mutex mu_;
  std::map<std::tuple<std::string, std::string, int>, std::uint64_t> requests_;
  std::map<std::string, Histogram> latency_;
  std::array<std::atomic<std::uint64_t>, kRefusalReasons.size()> refusals_{};
  std::atomic<std::uint64_t> total_{0};
};

// Appends one histogram series in the text format: `name`_bucket for each
// upper bound (cumulative counts, as `cumulative` holds them) and +Inf,
// then _sum and _count. `labels` are the series' other labels, already
// escaped (`route="…"`), or empty.
void append_histogram(std::string& out, const std::string& name, const std::string& labels,
                      std::span<const double> bounds, std::span<const std::uint64_t> cumulative,
                      std::uint64_t count, double sum);

// Resident set size of this process in bytes (from /proc/self/statm), 0 if unknown.
std::uint64_t resident_bytes();

}  // namespace verbd::api
