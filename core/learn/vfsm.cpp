#include "core/learn/vfsm.h"

#include <algorithm>
#include <deque>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

namespace verbd {

namespace {

// Removes empty states (an edge labelled with the empty set fires on any
// state, so it carries nothing) and collapses repeats.
Pmts normalise(const Pmts& path) {
  Pmts out;
  for (const State& s : path) {
    if (!s.empty() && (out.empty() || out.back() != s)) out.push_back(s);
  }
  return out;
}

}  // namespace

Vfsm::Vfsm() : out_(1), in_labels_(1), terminal_(1, 0), dist_(1, kUnreachable) {}

std::size_t Vfsm::edge_count() const {
  std::size_t n = 0;
  for (const auto& e : out_) n += e.size();
  return n;
}

Vfsm Vfsm::from_paths(const std::vector<Pmts>& paths) {
  // Prefix tree over label sets.
  std::vector<std::vector<Edge>> tree(1);
  for (const Pmts& raw : paths) {
    const Pmts path = normalise(raw);
    NodeId cur = kStart;
    for (const State& s : path) {
      auto it = std::find_if(tree[cur].begin(), tree[cur].end(),
                             [&](const Edge& e) { return e.label == s; });
      if (it != tree[cur].end()) {
        cur = it->to;
      } else {
        const auto next = static_cast<NodeId>(tree.size());
        tree[cur].push_back({next, s});
        tree.emplace_back();
        cur = next;
      }
    }
  }
  Vfsm m;
  if (tree[kStart].empty()) return m;
  // Merge the leaves into one terminal and number nodes breadth first, edges
  // in label order, so equal path sets give equal machines.
  std::vector<NodeId> id(tree.size(), kUnreachable);
  id[kStart] = kStart;
  std::vector<NodeId> order{kStart};
  for (std::size_t k = 0; k < order.size(); ++k) {
    auto& edges = tree[order[k]];
    std::sort(edges.begin(), edges.end(), [](const Edge& a, const Edge& b) { return a.label < b.label; });
    for (const Edge& e : edges) {
      if (!tree[e.to].empty() && id[e.to] == kUnreachable) {
        id[e.to] = static_cast<NodeId>(order.size());
        order.push_back(e.to);
      }
    }
  }
  const auto terminal = static_cast<NodeId>(order.size());
  m.out_.assign(order.size() + 1, {});
  for (std::size_t k = 0; k < order.size(); ++k) {
    for (const Edge& e : tree[order[k]]) {
      const NodeId to = tree[e.to].empty() ? terminal : id[e.to];
      auto& out = m.out_[k];
      // Two leaves reached by the same label from one node are one edge now.
      if (std::none_of(out.begin(), out.end(),
                       [&](const Edge& x) { return x.to == to && x.label == e.label; })) {
        out.push_back({to, e.label});
      }
    }
  }
  m.terminal_.assign(m.out_.size(), 0);
  m.terminal_[terminal] = 1;
  m.finish();
  return m;
}

void Vfsm::finish() {
  const std::size_t n = out_.size();
  in_labels_.assign(n, {});
  std::vector<std::vector<NodeId>> preds(n);
  for (NodeId a = 0; a < n; ++a) {
    for (const Edge& e : out_[a]) {
      auto& labels = in_labels_[e.to];
      if (std::find(labels.begin(), labels.end(), e.label) == labels.end()) labels.push_back(e.label);
      preds[e.to].push_back(a);
    }
  }
  // Breadth-first from the terminals over reversed edges: each node is
  // visited once, so a cycle cannot loop.
  dist_.assign(n, kUnreachable);
  std::deque<NodeId> queue;
  for (NodeId a = 0; a < n; ++a) {
    if (terminal_[a]) {
      dist_[a] = 0;
      queue.push_back(a);
    }
  }
  while (!queue.empty()) {
    const NodeId a = queue.front();
    queue.pop_front();
    for (NodeId p : preds[a]) {
      if (dist_[p] == kUnreachable) {
        dist_[p] = dist_[a] + 1;
        queue.push_back(p);
      }
    }
  }
  // Longest start-to-terminal path by Kahn's order (the graph is a DAG;
  // from_json rejects cycles before calling this).
  std::vector<std::int32_t> indeg(n, 0), longest(n, -1);
  for (NodeId a = 0; a < n; ++a) {
    for (const Edge& e : out_[a]) ++indeg[e.to];
  }
  std::vector<NodeId> ready;
  for (NodeId a = 0; a < n; ++a) {
    if (indeg[a] == 0) ready.push_back(a);
  }
  longest[kStart] = 0;
  depth_ = 0;
  while (!ready.empty()) {
    const NodeId a = ready.back();
    ready.pop_back();
    for (const Edge& e : out_[a]) {
      if (longest[a] >= 0) longest[e.to] = std::max(longest[e.to], longest[a] + 1);
      if (--indeg[e.to] == 0) ready.push_back(e.to);
    }
    if (terminal_[a] && longest[a] > depth_) depth_ = longest[a];
  }
}

bool path_contains(const Pmts& a, const Pmts& b) {
  if (b.size() >= a.size()) return false;
  for (std::size_t off = 0; off + b.size() <= a.size(); ++off) {
    bool all = true;
    for (std::size_t k = 0; k < b.size() && all; ++k) all = a[off + k].is_superset_of(b[k]);
    if (all) return true;
  }
  return false;
}

void add_most_general(std::vector<Pmts>& stored, Pmts path) {
  if (path.empty()) return;  // an empty path would be contained in every other
  for (const Pmts& s : stored) {
    if (s == path || path_contains(path, s)) return;
  }
  std::erase_if(stored, [&](const Pmts& s) { return path_contains(s, path); });
  stored.push_back(std::move(path));
}

Vfsm learn_core_vfsm(const std::vector<Pmts>& traces) {
  std::vector<Pmts> paths;
  for (const Pmts& t : traces) add_most_general(paths, normalise(t));
  return Vfsm::from_paths(paths);
}

SignatureVfsm learn_signature_vfsm(const std::vector<FluentTrace>& traces,
                                   const SymbolTable& symbols,
                                   const SignatureVfsmOptions& options) {
  SignatureVfsm result;
  if (traces.empty()) {
    result.note = "no positive trace: the machine is empty";
    return result;
  }
  SignatureOptions so;
  so.prune_every = 0;  // the fraction below is the only pruning
  so.keep_rows = true;
  Signature sig(so);
  std::vector<QualitativeSequence> seqs;
  for (const FluentTrace& t : traces) {
    seqs.push_back(make_sequence(t.fluents, symbols, options.sequence));
    sig.update(seqs.back().tokens);
  }
  const double count = static_cast<double>(sig.count());
  for (double fraction = options.fraction;; fraction /= 2) {
    // Below one trace's worth the fraction keeps every token: the last try.
    const bool last = fraction * count <= 1.0;
    const double need = last ? 1.0 : fraction * count;
    std::set<std::uint32_t> surviving;
    for (const auto& tok : sig.tokens()) {
      if (tok.weight >= need - 1e-9) surviving.insert(tok.uid);
    }
    std::vector<Pmts> paths;
    for (std::size_t i = 0; i < traces.size(); ++i) {
      std::vector<std::uint8_t> keep(traces[i].fluents.size(), 0);
      const auto& row = sig.rows()[i];
      for (std::size_t t = 0; t < row.size(); ++t) {
        if (surviving.count(row[t])) {
          keep[seqs[i].sources[t].first] = 1;
          keep[seqs[i].sources[t].second] = 1;
        }
      }
      std::vector<Fluent> kept;
      for (std::size_t f = 0; f < keep.size(); ++f) {
        if (keep[f]) kept.push_back(traces[i].fluents[f]);
      }
      const std::int32_t length = std::max(traces[i].length, trace_length(kept));
      auto pmts = pmts_from_fluents(kept, length);
      if (pmts) add_most_general(paths, normalise(*pmts));
    }
    if (!paths.empty()) {
      result.machine = Vfsm::from_paths(paths);
      result.paths = std::move(paths);
      result.fraction_used = last ? 1.0 / count : fraction;
      if (result.fraction_used < options.fraction) {
        result.note = "pruning at fraction " + std::to_string(options.fraction) +
                      " left no fluent; used " + std::to_string(result.fraction_used);
      }
      return result;
    }
    if (last) break;
  }
  result.note = "no trace has an Allen token: the machine is empty";
  return result;
}

nlohmann::json Vfsm::to_json(const SymbolTable& symbols) const {
  nlohmann::json edges = nlohmann::json::array();
  std::vector<NodeId> terminals;
  for (NodeId a = 0; a < out_.size(); ++a) {
    if (terminal_[a]) terminals.push_back(a);
    for (const Edge& e : out_[a]) {
      std::vector<std::string> label;
      for (PropId p : e.label.props()) label.push_back(symbols.name(p));
      std::sort(label.begin(), label.end());
      edges.push_back({{"from", a}, {"to", e.to}, {"label", label}});
    }
  }
  return {{"format", "verbd.vfsm/1"},
          {"nodes", out_.size()},
          {"terminal", terminals},
          {"edges", std::move(edges)}};
}

Result<Vfsm> Vfsm::from_json(const nlohmann::json& j, SymbolTable& symbols) {
  try {
    if (!j.is_object() || j.value("format", "") != "verbd.vfsm/1") {
      return Error{"expected an object with \"format\": \"verbd.vfsm/1\"", "format"};
    }
    const auto n = j.at("nodes").get<std::size_t>();
    if (n < 1 || n > (std::size_t{1} << 24)) return Error{"must be between 1 and 2^24", "nodes"};
    Vfsm m;
    m.out_.assign(n, {});
    m.terminal_.assign(n, 0);
    for (auto t : j.at("terminal").get<std::vector<std::size_t>>()) {
      if (t >= n) return Error{"node " + std::to_string(t) + " out of range", "terminal"};
      m.terminal_[t] = 1;
    }
    const auto& edges = j.at("edges");
    for (std::size_t k = 0; k < edges.size(); ++k) {
      const auto from = edges[k].at("from").get<std::size_t>();
      const auto to = edges[k].at("to").get<std::size_t>();
      if (from >= n || to >= n) return Error{"node out of range", "edges[" + std::to_string(k) + "]"};
      std::vector<PropId> label;
      for (const auto& p : edges[k].at("label")) label.push_back(symbols.intern(p.get<std::string>()));
      m.out_[from].push_back({static_cast<NodeId>(to), State(std::move(label))});
    }
    // Reject cycles: every search assumes none, and a cyclic machine from
    // outside must not make one loop.
    std::vector<std::int32_t> indeg(n, 0);
    for (const auto& out : m.out_) {
      for (const Edge& e : out) ++indeg[e.to];
    }
    std::vector<NodeId> ready;
    for (NodeId a = 0; a < n; ++a) {
      if (indeg[a] == 0) ready.push_back(a);
    }
    std::size_t seen = 0;
    while (!ready.empty()) {
      const NodeId a = ready.back();
      ready.pop_back();
      ++seen;
      for (const Edge& e : m.out_[a]) {
        if (--indeg[e.to] == 0) ready.push_back(e.to);
      }
    }
    if (seen != n) return Error{"the machine has a cycle", "edges"};
    m.finish();
    return m;
  } catch (const nlohmann::json::exception& e) {
    return Error{std::string("malformed VFSM JSON: ") + e.what(), ""};
  }
}

namespace {
std::string dot_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') out.push_back('\\');
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out.push_back(c);
  }
  return out;
}
}  // namespace

std::string Vfsm::to_dot(const SymbolTable& symbols, const std::string& name,
                         const std::string& accept_color) const {
  std::string out = "digraph \"" + dot_escape(name) + "\" {\n  rankdir=LR;\n";
  out += "  node [shape=circle];\n";
  for (NodeId a = 0; a < out_.size(); ++a) {
    out += "  n" + std::to_string(a);
    if (terminal_[a]) {
      out += " [shape=doublecircle, color=\"" + dot_escape(accept_color) + "\"]";
    } else if (a == kStart) {
      out += " [shape=circle, style=bold, label=\"start\"]";
    }
    out += ";\n";
  }
  for (NodeId a = 0; a < out_.size(); ++a) {
    for (const Edge& e : out_[a]) {
      std::vector<std::string> label;
      for (PropId p : e.label.props()) label.push_back(symbols.name(p));
      std::sort(label.begin(), label.end());
      std::string text;
      for (std::size_t i = 0; i < label.size(); ++i) text += (i ? "\n" : "") + label[i];
      out += "  n" + std::to_string(a) + " -> n" + std::to_string(e.to) + " [label=\"" +
             dot_escape(text) + "\"];\n";
    }
  }
  return out + "}\n";
}

}  // namespace verbd
