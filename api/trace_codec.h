// Trace decoding: turns the `trace` member of a request — whatever format it
// comes in — into the relational form (RelationalTrace) that the
// store and the classifiers read, validating every field on the way.
//
// Formats are pluggable: a TraceFormat names its key in the trace object
// and decodes it. Built in: "states" (the true propositions per step),
// "fluents" (intervals) and "tracks" (raw object states per step, turned
// into relational states by the WW2D extractor, core/sim/relations.h; at
// most sim::kMaxTrackObjects objects, min(kMaxTrackFrames, max_steps)
// frames and 10 million (object pair, frame) combinations). A trace object
// must hold exactly one registered format key. A decoded trace whose
// expansion (Allen pairs, one state per step) passes the WorkLimits is
// refused with 422 "too-much-work".
//
// A TraceCodecs is filled once at start-up and then only read: concurrent
// decode() calls are safe (each decode interns into its own SymbolTable).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "api/limits.h"
#include "api/problem.h"
#include "core/learn/training.h"
#include "core/qual/relational_trace.h"
#include "storage/codecs.h"

namespace verbd::api {

struct TraceLimits {
  std::size_t max_proposition_bytes = 1024;
  std::int32_t max_steps = 1'000'000;
  std::size_t max_fluents = 1'000'000;
};

// A decode result: the relational form or the problem (422 naming the field).
struct DecodedTrace {
  std::string format;
  RelationalTrace relational;
};

template <typename T>
struct Decoded {
  std::optional<T> value;
  Problem problem;
  bool ok() const { return value.has_value(); }
};

class TraceFormat {
 public:
  virtual ~TraceFormat() = default;
  // The member of the trace object that selects this format.
  virtual std::string key() const = 0;
  // Decodes `trace` (the whole trace object); `path` prefixes field paths.
  virtual Decoded<RelationalTrace> decode(const nlohmann::json& trace, const std::string& path,
                                                   const TraceLimits& limits) const = 0;
};

class TraceCodecs {
 public:
  // With the built-in formats "states", "fluents" and "tracks".
  TraceCodecs();
  void add(std::unique_ptr<TraceFormat> format);
  std::vector<std::string> keys() const;
  const TraceLimits& limits() const { return limits_; }
  void set_limits(const TraceLimits& l) { limits_ = l; }
  // decode() refuses a trace past these (check_trace_work, api/limits.h).
  void set_work_limits(const WorkLimits& l) { work_ = l; }

  Decoded<DecodedTrace> decode(const nlohmann::json& trace, const std::string& path) const;

 private:
  std::vector<std::unique_ptr<TraceFormat>> formats_;
  TraceLimits limits_;
  WorkLimits work_;
};

// Checks one proposition string: non-empty, not longer than the limit, no
// control characters.
std::optional<Problem> check_proposition(const nlohmann::json& p, const std::string& path,
                                         const TraceLimits& limits);

}  // namespace verbd::api
