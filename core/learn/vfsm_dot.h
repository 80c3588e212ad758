// Graphviz DOT of Verb FSMs — the one DOT writer, used by the model route
// (GET /v1/verbs/{verb}/model?format=dot|svg, which api/graphviz.cpp renders
// to SVG) and by tests and tools. Edge labels are the proposition sets, one
// literal a line, sorted; terminal nodes are double circles in the accept
// colour (green for a positive machine, red for a negative one).
//
// Every text that comes from outside (verb names, proposition names) goes
// through dot_escape, so no name can end a DOT string or inject attributes.
// Pure functions of their arguments; thread-safe.
#pragma once

#include <string>
#include <string_view>

#include "core/learn/vfsm.h"
#include "core/qual/symbol_table.h"

namespace verbd {

// The content of a DOT double-quoted string showing `text` as written:
// backslash and quote escaped, a line break as \n (Graphviz's centred line
// break), '&' as "&amp;" (Graphviz reads labels' entities, so a bare '&'
// could start one), other control characters dropped. Bytes from 0x80 up
// pass unchanged: DOT is read as UTF-8, so non-ASCII names stay readable.
std::string dot_escape(std::string_view text);

// One machine as a digraph named `name`.
std::string vfsm_dot(const Vfsm& machine, const SymbolTable& symbols, const std::string& name,
                     const std::string& accept_color);

// A verb's two machines as one digraph: cluster "positive" (accepting nodes
// green, node ids p0, p1, …) and cluster "negative" (violating nodes red,
// n0, n1, …).
std::string vfsm_pair_dot(const std::string& verb, const Vfsm& positive, const Vfsm& negative,
                          const SymbolTable& symbols);

}  // namespace verbd
