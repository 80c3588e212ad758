// The body of the trace-format fuzz harnesses (states_fuzz.cpp,
// fluents_fuzz.cpp, tracks_fuzz.cpp): the input is JSON text, parsed as the
// API parses request bodies (api/input.h: bounded nesting); an object that
// already holds the format's key is the whole trace object (so "length" and
// stray members get fuzzed too), anything else becomes the value of that
// key. The trace is then decoded by the API's TraceCodecs.
//
// The codecs get smaller step and fluent limits than the daemon's defaults:
// work proportional to those limits (a fluent spanning 10^6 steps) is the
// route work limits' concern (issue #17 finding 2), not a parser bug, and
// would only hide real findings behind -rss_limit_mb.
//
// Harness-local; single-threaded as libFuzzer calls it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "api/input.h"
#include "api/trace_codec.h"

namespace verbd::fuzz {

inline int decode_trace(const char* key, const std::uint8_t* data, std::size_t size) {
  static const api::TraceCodecs* codecs = [] {
    auto* c = new api::TraceCodecs();
    api::TraceLimits limits;
    limits.max_steps = 20'000;
    limits.max_fluents = 100'000;
    c->set_limits(limits);
    return c;
  }();
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto parsed = api::input::parse_json(text, "trace");
  if (parsed.problem) return 0;
  nlohmann::json trace = std::move(parsed.value);
  if (!trace.is_object() || !trace.contains(key)) trace = nlohmann::json{{key, std::move(trace)}};
  auto decoded = codecs->decode(trace, "trace");
  if (decoded.ok()) {
    (void)decoded.value->relational.fluents.size();
  } else {
    (void)api::input::dump(api::problem_json(decoded.problem, "/fuzz", "fuzz"));
  }
  return 0;
}

}  // namespace verbd::fuzz
