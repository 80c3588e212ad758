// Fluent: a proposition true over a half-open interval [start, end) of state
// indices. Conversion between a PMTS and its fluents, both ways. Pure
// functions; thread-safe.
#pragma once

#include <cstdint>
#include <vector>

#include "core/qual/result.h"
#include "core/qual/state.h"

namespace verbd {

struct Fluent {
  PropId prop = 0;
  std::int32_t start = 0;  // first step at which prop holds
  std::int32_t end = 0;    // first step after start at which it no longer holds

  friend bool operator==(const Fluent&, const Fluent&) = default;
};

// The maximal intervals over which each proposition holds. An interval still
// open at the end of the trace is closed at trace.size(). Ordered by start,
// then end, then proposition id.
std::vector<Fluent> fluents_from_pmts(const Pmts& trace);

// The PMTS of `length` states in which proposition p holds at step t exactly
// when some fluent of p has start <= t < end. Errors (naming the fluent's
// index) for a negative start, end < start, or end > length.
Result<Pmts> pmts_from_fluents(const std::vector<Fluent>& fluents, std::int32_t length);

// The one fluents → PMTS conversion: `length` states (none when length is
// negative) in which p holds at step t when some fluent of p has
// start <= t < end, each fluent clipped to [0, length). For input already
// checked (stored traces); pmts_from_fluents is the checking form.
Pmts states_of(const std::vector<Fluent>& fluents, std::int32_t length);

// The smallest length that holds every fluent (the largest end, or 0).
std::int32_t trace_length(const std::vector<Fluent>& fluents);

// Checks start >= 0 and end >= start for each fluent; the error names
// "fluents[i]".
Status validate_fluents(const std::vector<Fluent>& fluents);

}  // namespace verbd
