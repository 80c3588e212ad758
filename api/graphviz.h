// SVG of a DOT document, by running Graphviz `dot -Tsvg` as a subprocess with
// a timeout (killed when it runs over). The DOT itself is written by core's
// one DOT writer, core/learn/vfsm_dot.h (vfsm_pair_dot), included here for
// the routes that render a verb's machines. Thread-safe: each call forks its
// own child, which inherits no descriptor but its stdin/stdout pipes and
// /dev/null as stderr (no socket, no database file).
#pragma once

#include <chrono>
#include <string>

#include "core/learn/vfsm_dot.h"
#include "core/qual/result.h"

namespace verbd::api {

// Runs `dot -Tsvg` on `dot`; the SVG, or an error (where "format" when
// asking for format=dot instead helps): kNotFound when Graphviz is not
// installed, kUnavailable when it ran over `timeout` (it is killed),
// kInternal when it failed.
Result<std::string> render_svg(const std::string& dot, std::chrono::milliseconds timeout);

}  // namespace verbd::api
