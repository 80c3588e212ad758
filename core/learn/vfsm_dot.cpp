#include "core/learn/vfsm_dot.h"

#include <algorithm>
#include <vector>

namespace verbd {

std::string dot_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (unsigned char c : text) {
    if (c == '\\') out += "\\\\";
    else if (c == '"') out += "\\\"";
    else if (c == '\n') out += "\\n";
    else if (c == '&') out += "&amp;";
    else if (c < 0x20 || c == 0x7f) continue;
    else out += static_cast<char>(c);
  }
  return out;
}

namespace {

// The nodes and edges of `m`, ids `prefix`0, `prefix`1, …, each line
// indented by `indent`.
void machine_body(std::string& out, const std::string& indent, const std::string& prefix, const Vfsm& m,
                  const SymbolTable& symbols, const std::string& accept_color) {
  for (NodeId a = 0; a < m.node_count(); ++a) {
    out += indent + prefix + std::to_string(a);
    if (m.is_terminal(a)) {
      out += " [shape=doublecircle, color=\"" + dot_escape(accept_color) + "\", label=\"" + std::to_string(a) +
             "\"]";
    } else if (a == Vfsm::kStart) {
      out += " [shape=circle, style=bold, label=\"start\"]";
    } else {
      out += " [shape=circle, label=\"" + std::to_string(a) + "\"]";
    }
    out += ";\n";
  }
  for (NodeId a = 0; a < m.node_count(); ++a) {
    for (const Vfsm::Edge& e : m.out_edges(a)) {
      std::vector<std::string> label;
      for (PropId p : e.label.props()) label.push_back(literal_name(symbols, p));
      std::sort(label.begin(), label.end());
      std::string text;
      for (std::size_t i = 0; i < label.size(); ++i) text += (i ? "\n" : "") + label[i];
      out += indent + prefix + std::to_string(a) + " -> " + prefix + std::to_string(e.to) + " [label=\"" +
             dot_escape(text) + "\"];\n";
    }
  }
}

std::string graph_head(const std::string& name) {
  return "digraph \"" + dot_escape(name) + "\" {\n  rankdir=LR;\n  node [shape=circle];\n";
}

void cluster(std::string& out, const std::string& prefix, const std::string& title, const Vfsm& m,
             const SymbolTable& symbols, const std::string& color) {
  out += "  subgraph \"cluster_" + prefix + "\" {\n    label=\"" + dot_escape(title) + "\";\n";
  machine_body(out, "    ", prefix, m, symbols, color);
  out += "  }\n";
}

}  // namespace

std::string vfsm_dot(const Vfsm& machine, const SymbolTable& symbols, const std::string& name,
                     const std::string& accept_color) {
  std::string out = graph_head(name);
  machine_body(out, "  ", "n", machine, symbols, accept_color);
  return out + "}\n";
}

std::string vfsm_pair_dot(const std::string& verb, const Vfsm& positive, const Vfsm& negative,
                          const SymbolTable& symbols) {
  std::string out = graph_head(verb);
  cluster(out, "p", verb + ": positive", positive, symbols, "green");
  cluster(out, "n", verb + ": negative", negative, symbols, "red");
  return out + "}\n";
}

}  // namespace verbd
