// SVG of a DOT document, by running Graphviz `dot -Tsvg` as a subprocess with
// a timeout (killed when it runs over). The DOT itself is written by core's
// one DOT writer, core/learn/vfsm_dot.h (vfsm_pair_dot), included here for
// the routes that render a verb's machines. Thread-safe: each call forks its
// own child.
#pragma once

#include <chrono>
#include <optional>
#include <string>

#include "api/problem.h"
#include "core/learn/vfsm_dot.h"

namespace verbd::api {

// Runs `dot -Tsvg` on `dot`; the SVG, or a problem: 503 when Graphviz is not
// installed, 503 when it ran over `timeout` (it is killed), 500 when it failed.
std::optional<std::string> render_svg(const std::string& dot, std::chrono::milliseconds timeout, Problem* problem);

}  // namespace verbd::api
