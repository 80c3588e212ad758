#include "api/limits.h"

#include <algorithm>
#include <limits>
#include <vector>

namespace verbd::api {

std::size_t saturating_add(std::size_t a, std::size_t b) {
  std::size_t sum = 0;
  return __builtin_add_overflow(a, b, &sum) ? std::numeric_limits<std::size_t>::max() : sum;
}

std::size_t saturating_mul(std::size_t a, std::size_t b) {
  std::size_t product = 0;
  return __builtin_mul_overflow(a, b, &product) ? std::numeric_limits<std::size_t>::max() : product;
}

Problem too_much_work(const std::string& what, std::size_t estimate, std::size_t limit, const std::string& flag,
                      const std::string& field) {
  return Problem{422, "too-much-work",
                 what + " is " + std::to_string(estimate) + "; at most " + std::to_string(limit) +
                     " are accepted (the server's --" + flag + ")",
                 field};
}

std::size_t allen_pairs(const RelationalTrace& trace, std::int32_t window) {
  const std::size_t n = trace.fluents.size();
  if (window <= 0) return n < 2 ? 0 : n * (n - 1) / 2;
  // Ordered by end, a pair (i < j) is related when end_i > start_j - window:
  // for each j those i form the tail of the ends before it.
  std::vector<std::pair<std::int64_t, std::int64_t>> by_end;  // (end, start)
  by_end.reserve(n);
  for (const auto& f : trace.fluents) by_end.emplace_back(f.end, f.start);
  std::sort(by_end.begin(), by_end.end());
  std::size_t pairs = 0;
  for (std::size_t j = 0; j < n; ++j) {
    const std::int64_t bound = by_end[j].second - window;
    const auto first = std::upper_bound(by_end.begin(), by_end.begin() + static_cast<std::ptrdiff_t>(j),
                                        std::make_pair(bound, std::numeric_limits<std::int64_t>::max()));
    pairs += j - static_cast<std::size_t>(first - by_end.begin());
  }
  return pairs;
}

std::size_t trace_cells(const RelationalTrace& trace) {
  std::size_t cells = static_cast<std::size_t>(std::max<std::int32_t>(trace.length, 0));
  for (const auto& f : trace.fluents) {
    if (f.end > f.start) cells = saturating_add(cells, static_cast<std::size_t>(f.end - f.start));
  }
  return cells;
}

std::optional<Problem> check_trace_work(const RelationalTrace& trace, const WorkLimits& limits,
                                        const std::string& path) {
  const std::size_t cells = trace_cells(trace);
  if (cells > limits.max_trace_cells) {
    return too_much_work("the trace's steps plus fluent durations (its size as one state per step)", cells,
                         limits.max_trace_cells, "max-trace-cells", path);
  }
  const std::size_t pairs = allen_pairs(trace, SequenceOptions{}.window);
  if (pairs > limits.max_allen_pairs) {
    return too_much_work("the number of related fluent pairs (Allen relations) in the trace", pairs,
                         limits.max_allen_pairs, "max-allen-pairs", path);
  }
  return std::nullopt;
}

YamlShape yaml_shape(const std::string& text) {
  std::size_t nodes = 1;
  std::size_t depth = 0, deepest = 0;
  char quote = 0;        // inside a quoted scalar: its quote character
  bool comment = false;
  bool line_start = true;
  char prev = '\n';      // the previous character outside quotes
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++nodes;  // every line may hold a node, quoted or not
    if (quote != 0) {
      if (quote == '"' && c == '\\') ++i;
      else if (c == quote) quote = 0;
      prev = c;
      continue;
    }
    if (c == '\n') {
      comment = false;
      line_start = true;
      prev = c;
      continue;
    }
    if (comment) continue;
    // A quote opens a quoted scalar only where a scalar can begin; inside a
    // plain scalar (don't) it is an ordinary character.
    const bool scalar_start = prev == '\n' || prev == ' ' || prev == '\t' || prev == '[' || prev == '{' ||
                              prev == ',' || prev == ':' || prev == '-';
    switch (c) {
      case '"':
      case '\'':
        if (scalar_start) quote = c;
        break;
      case '#':
        if (prev == ' ' || prev == '\t' || prev == '\n') comment = true;
        break;
      case '[':
      case '{':
        deepest = std::max(deepest, ++depth);
        ++nodes;
        break;
      case ']':
      case '}':
        if (depth > 0) --depth;
        break;
      case ',':
      case ':': ++nodes; break;
      case '-':
        if (line_start) ++nodes;
        break;
      default: break;
    }
    if (c != ' ' && c != '\t' && c != '-') line_start = false;
    prev = c;
  }
  return {nodes, deepest};
}

std::optional<Problem> check_yaml_shape(const std::string& text, const WorkLimits& limits) {
  const YamlShape shape = yaml_shape(text);
  if (shape.flow_depth > kMaxYamlFlowDepth) {
    return Problem::bad_request("the YAML nests flow collections ([ ], { }) deeper than " +
                                    std::to_string(kMaxYamlFlowDepth) + " levels",
                                "body");
  }
  if (shape.nodes > limits.max_scenario_nodes) {
    return too_much_work("the YAML body's node count (scalars, sequences and maps; estimated)", shape.nodes,
                         limits.max_scenario_nodes, "max-scenario-nodes", "body");
  }
  return std::nullopt;
}

}  // namespace verbd::api
