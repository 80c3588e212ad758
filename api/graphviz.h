// Graphviz output of Verb FSMs: one DOT document with a verb's positive and
// negative machines as two clusters (labels escaped for DOT), and SVG by
// running Graphviz `dot -Tsvg` as a subprocess with a timeout (killed when it
// runs over). Thread-safe: each call forks its own child.
#pragma once

#include <chrono>
#include <string>

#include "core/learn/vfsm.h"
#include "core/qual/result.h"
#include "core/qual/symbol_table.h"

namespace verbd::api {

// A DOT string literal's content: backslashes, quotes and line breaks
// escaped, other control characters dropped, '&' written as an entity so
// that Graphviz does not read it as the start of one.
std::string dot_escape_label(const std::string& text);

// The two machines as one digraph: cluster "positive" (accepting nodes
// green) and cluster "negative" (violating nodes red).
std::string vfsm_pair_dot(const std::string& verb, const Vfsm& positive, const Vfsm& negative,
                          const SymbolTable& symbols);

// Runs `dot -Tsvg` on `dot`; the SVG, or an error (where "format" when
// asking for format=dot instead helps): kNotFound when Graphviz is not
// installed, kUnavailable when it ran over `timeout` (it is killed),
// kInternal when it failed.
Result<std::string> render_svg(const std::string& dot, std::chrono::milliseconds timeout);

}  // namespace verbd::api
