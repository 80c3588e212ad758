#include "core/learn/vfsm.h"

#include <algorithm>
#include <deque>
#include <limits>
#include <map>

#include "core/learn/vfsm_paths.h"
#include "core/qual/proposition.h"

namespace verbd {

// See vfsm_paths.h: the one normal form every path is built from.
Pmts normalise_path(const Pmts& path) {
  Pmts out;
  for (const State& s : path) {
    if (out.empty() ? !s.empty() : out.back() != s) out.push_back(s);
  }
  if (!out.empty() && out.back().empty()) out.pop_back();
  return out;
}

Vfsm::Vfsm() : out_(1), in_labels_(1), terminal_(1, 0), dist_(1, kUnreachable), stages_(1) {}

std::size_t Vfsm::edge_count() const {
  std::size_t n = 0;
  for (const auto& e : out_) n += e.size();
  return n;
}

Vfsm Vfsm::from_paths(const std::vector<Pmts>& paths) {
  // Prefix tree over label sets.
  std::vector<std::vector<Edge>> tree(1);
  for (const Pmts& raw : paths) {
    const Pmts path = normalise_path(raw);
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

double Vfsm::StageStats::of(PropId p) const {
  const auto it = std::lower_bound(share.begin(), share.end(), p,
                                   [](const std::pair<PropId, double>& e, PropId q) { return e.first < q; });
  return it != share.end() && it->first == p ? it->second : 0.0;
}

Vfsm Vfsm::with_stage_stats(const std::vector<Pmts>& traces) const {
  Vfsm m = *this;
  const std::size_t n = out_.size();
  std::vector<std::map<PropId, std::int64_t>> held(n);
  m.stages_.assign(n, {});
  for (const Pmts& trace : traces) {
    std::vector<std::uint8_t> active(n, 0), next(n, 0);
    active[kStart] = 1;
    for (const State& s : trace) {
      // One step of the tracking semantics: the start is always active, an
      // out-edge of an active node fires on a satisfied label, a node stays
      // active while one of its in-labels holds. (Not StreamingRecognizer:
      // core/learn is below core/recognize, and the recognizer ends its runs
      // at acceptance, where this keeps the terminal active while its label
      // holds, so that dwelling at the goal is no stage's step.)
      std::fill(next.begin(), next.end(), 0);
      next[kStart] = 1;
      for (NodeId a = 0; a < n; ++a) {
        if (!active[a]) continue;
        if (a != kStart && std::any_of(in_labels_[a].begin(), in_labels_[a].end(),
                                       [&](const State& l) { return s.satisfies(l); })) {
          next[a] = 1;
        }
        for (const Edge& e : out_[a]) {
          if (s.satisfies(e.label)) next[e.to] = 1;
        }
      }
      std::swap(active, next);
      NodeId stage = kStart;
      bool accepted = false;
      for (NodeId a = 1; a < n; ++a) {
        if (!active[a]) continue;
        if (terminal_[a]) accepted = true;
        if (!terminal_[a] && dist_[a] < dist_[stage]) stage = a;
      }
      if (accepted) continue;  // the verb is done: not a stage's step
      ++m.stages_[stage].steps;
      for (PropId p : s.props()) {
        if (!is_negated(p)) ++held[stage][p];
      }
    }
  }
  for (NodeId a = 0; a < n; ++a) {
    for (const auto& [p, c] : held[a]) {
      m.stages_[a].share.emplace_back(p, static_cast<double>(c) / static_cast<double>(m.stages_[a].steps));
    }
  }
  return m;
}

Vfsm Vfsm::with_contact_orders(const std::vector<Pmts>& traces, const SymbolTable& symbols) const {
  Vfsm m = *this;
  m.orders_.clear();
  if (traces.size() < 2) return m;
  std::map<PropId, bool> contact;  // parsed once per id
  auto is_contact = [&](PropId p) {
    auto it = contact.find(p);
    if (it == contact.end()) it = contact.emplace(p, as_contact(symbols.name(p)).has_value()).first;
    return it->second;
  };
  // First step of each contact, per trace; kept: the contacts every trace has.
  std::map<PropId, std::vector<std::size_t>> first;
  for (std::size_t i = 0; i < traces.size(); ++i) {
    for (std::size_t t = 0; t < traces[i].size(); ++t) {
      for (PropId p : traces[i][t].props()) {
        if (is_negated(p) || !is_contact(p)) continue;
        auto& f = first[p];
        f.resize(traces.size(), std::numeric_limits<std::size_t>::max());
        f[i] = std::min(f[i], t);
      }
    }
  }
  std::erase_if(first, [](const auto& e) {
    return std::any_of(e.second.begin(), e.second.end(),
                       [](std::size_t t) { return t == std::numeric_limits<std::size_t>::max(); });
  });
  for (const auto& [a, fa] : first) {
    for (const auto& [b, fb] : first) {
      bool always = a != b;
      for (std::size_t i = 0; i < traces.size() && always; ++i) always = fa[i] < fb[i];
      if (always) m.orders_.emplace_back(a, b);
    }
  }
  return m;
}

bool Vfsm::has_stage_stats() const {
  return std::any_of(stages_.begin(), stages_.end(), [](const StageStats& s) { return s.steps > 0; });
}

void Vfsm::finish() {
  const std::size_t n = out_.size();
  stages_.resize(n);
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

std::optional<Proposition> as_contact(std::string_view name) {
  auto prop = parse_proposition(name);
  if (!prop || prop->relation != "Collision" || prop->args.size() != 2 || prop->args[0] == prop->args[1]) {
    return std::nullopt;
  }
  return std::move(*prop);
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

}  // namespace verbd
