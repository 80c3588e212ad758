// Work limits: how much work one request may cause, estimated from its parsed
// input before the work is done, and the refusal a client gets past a limit.
//
// Every limit is a `verbd serve` flag (server/serve_config.cpp) that reaches
// the routes through ApiOptions::work_limits; the defaults leave the authors'
// data (Kerr's Lisp sets, the WW2D teacher scenarios) well inside them. The
// estimators are cheap (at most n log n in the fluents) and never allocate in
// proportion to the work they bound.
//
// Refusals are 422 problems of type "too-much-work" whose detail names the
// estimate, the limit and its flag; the field is the part of the request that
// causes the work. Plain values and pure functions; thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "api/problem.h"
#include "core/learn/training.h"
#include "core/qual/relational_trace.h"

namespace verbd::api {

struct WorkLimits {
  // Allen-related fluent pairs of one trace (tokens of its qualitative
  // sequence; quadratic in the fluents alive at once). Kerr's largest
  // episode (mocap/walk) has 0.96 million. --max-allen-pairs
  std::size_t max_allen_pairs = 4'000'000;
  // Steps plus the sum of fluent durations of one trace: the size of its
  // state-per-step form, which recognition and learning expand it into.
  // Kerr's largest: 71 000. --max-trace-cells
  std::size_t max_trace_cells = 10'000'000;
  // POST /v1/recognize: (verb, binding) pairs searched x (trace cells + steps
  // x the recognizers' work per step, StreamingRecognizer::step_work).
  // --max-recognition-work
  std::size_t max_recognition_work = 200'000'000;
  // Match values one alignment computes (alignment_matches, core/learn/
  // alignment.h): POST /v1/classify sums them over the verbs it ranks
  // (signature: pairs of equal tokens of the query and a signature; knn: the
  // bit-parallel LCS's column steps against every stored sequence), and a
  // training sequence past it is left out of its verb's signature.
  // --max-alignment-work
  std::size_t max_alignment_work = kDefaultMaxAlignmentWork;
  // (Recognizers per stream and in all streams: StreamOptions, api/streams.h.)
  // Executions and episodes: UCT iterations per decision x planner threads
  // (each iteration adds a tree node per thread, kept for the decision; 2
  // million on one thread is a job of minutes). --max-planning-iterations
  std::int64_t max_planning_iterations = 4'000'000;
  // POST /v1/scenarios: YAML nodes (scalars, sequences, maps) of one body,
  // counted by a scan before the document is built (a node costs ~0.5 KB).
  // --max-scenario-nodes
  std::size_t max_scenario_nodes = 200'000;
};

// Work estimates' arithmetic: the largest size_t instead of an overflow.
std::size_t saturating_add(std::size_t a, std::size_t b);
std::size_t saturating_mul(std::size_t a, std::size_t b);

// The 422 "too-much-work" problem: "<what> is <estimate>; at most <limit>
// are accepted (--<flag>)".
Problem too_much_work(const std::string& what, std::size_t estimate, std::size_t limit, const std::string& flag,
                      const std::string& field);

// Exactly the pairs sequence_of would relate (b.start - a.end < window;
// window 0: every pair), counted without forming them.
std::size_t allen_pairs(const RelationalTrace& trace, std::int32_t window);
// trace.length + the sum of fluent durations (saturating).
std::size_t trace_cells(const RelationalTrace& trace);
// The problem for a decoded trace past max_allen_pairs or max_trace_cells.
std::optional<Problem> check_trace_work(const RelationalTrace& trace, const WorkLimits& limits,
                                        const std::string& path);

// The shape of a YAML text as a scan sees it, before anything is built:
// `nodes` bounds its nodes from above (flow separators and block entries
// outside quotes and comments, plus one per line); `flow_depth` is the
// deepest nesting of [ ] and { }.
struct YamlShape {
  std::size_t nodes = 0;
  std::size_t flow_depth = 0;
};
YamlShape yaml_shape(const std::string& text);

inline constexpr std::size_t kMaxYamlFlowDepth = 64;
// A 400 past kMaxYamlFlowDepth, a 422 "too-much-work" past max_scenario_nodes.
std::optional<Problem> check_yaml_shape(const std::string& text, const WorkLimits& limits);

}  // namespace verbd::api
