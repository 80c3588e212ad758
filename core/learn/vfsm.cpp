#include "core/learn/vfsm.h"

#include <algorithm>
#include <deque>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>

#include "core/qual/proposition.h"

namespace verbd {

namespace {

// Collapses repeats and trims empty states at both ends (an edge labelled
// with the empty set fires on any state, so a leading or trailing one
// carries nothing). An empty state inside a path stays: it is a wait — its
// node loops on every state — between the stages around it, as in go_via's
// "touch the waypoint, …, touch the place".
Pmts normalise(const Pmts& path) {
  Pmts out;
  for (const State& s : path) {
    if (out.empty() ? !s.empty() : out.back() != s) out.push_back(s);
  }
  if (!out.empty() && out.back().empty()) out.pop_back();
  return out;
}

// "(p equals q)" where q is p's relation with its two arguments swapped:
// a symmetric relation and its twin (DistanceDecreased(a,b) and (b,a)) hold
// over the same steps in every trace that has either, so the token says
// nothing about time and would keep any proposition seen often enough.
class TwinTokens {
 public:
  explicit TwinTokens(const SymbolTable& symbols) : symbols_(symbols) {}
  bool operator()(TokenKey key) {
    auto [it, fresh] = cache_.try_emplace(key, false);
    if (fresh) {
      const AllenToken t = AllenToken::from_key(key);
      if (t.rel == AllenRelation::kEquals) {
        auto a = parse_proposition(symbols_.name(t.first));
        auto b = parse_proposition(symbols_.name(t.second));
        it->second = a.ok() && b.ok() && a->relation == b->relation && a->args.size() == 2 &&
                     b->args.size() == 2 && a->args[0] == b->args[1] && a->args[1] == b->args[0];
      }
    }
    return it->second;
  }

 private:
  const SymbolTable& symbols_;
  std::map<TokenKey, bool> cache_;
};

// The most general paths of the traces (kept fluents and lengths) restricted
// to the propositions `props`; `covered`, when given, counts the traces that
// still have a non-empty path.
std::vector<Pmts> projected_paths(const std::vector<std::vector<Fluent>>& kept,
                                  const std::vector<std::int32_t>& lengths, const std::set<PropId>& props,
                                  std::size_t* covered = nullptr) {
  std::vector<Pmts> paths;
  if (covered) *covered = 0;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    std::vector<Fluent> fluents;
    for (const Fluent& f : kept[i]) {
      if (props.count(f.prop)) fluents.push_back(f);
    }
    auto pmts = pmts_from_fluents(fluents, std::max(lengths[i], trace_length(fluents)));
    if (!pmts) continue;
    Pmts path = normalise(*pmts);
    if (covered && !path.empty()) ++*covered;
    add_most_general(paths, std::move(path));
  }
  return paths;
}

// The consistency step: while the generalized traces disagree (more than one
// most general path), drop the least stable proposition — the one with the
// most fluents per trace holding it, i.e. the one that flickers (fluents split
// by a one-step gap count as one: a bump; a symmetric relation and its twin
// go together) — unless that would leave some trace without a path.
// Propositions that hold over long, single intervals in every trace (being
// at the place, touching the enemy) are what demonstrations share; the
// flicker of DistanceDecreased/Constant/Increased between them is what makes
// every demonstration's path its own. The propositions in `outcome` are
// never dropped (see until_outcome): then the paths may stay several.
//
// With `generalize` and an outcome (the traces end in contacts), every
// proposition but the `contacts` goes, whether the paths agree or not (still
// never leaving a trace without a path). The contacts are the events WW2D
// verbs are made of; the spatial relations between them (which way the
// agent faced, from which side it came, whether its distance fell at the
// last step) are incidental, and agreeing traces do not make them less so:
// go's demonstrations mostly face the place as they approach, and a machine
// learned from three that all did missed the go_via and avoid
// demonstrations that reached the place sideways or backwards. A trace set
// that ends in no contact (go violations: the agent left the place) keeps
// its relations: its contacts alone would say "touch the place".
std::vector<Pmts> consistent_paths(const std::vector<std::vector<Fluent>>& kept,
                                   const std::vector<std::int32_t>& lengths, const std::set<PropId>& outcome,
                                   const std::set<PropId>& contacts, bool generalize) {
  // Removal units: propositions with identical fluents in every trace.
  using Interval = std::tuple<std::size_t, std::int32_t, std::int32_t>;  // trace, start, end
  std::map<PropId, std::vector<Interval>> fluents_of;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    for (const Fluent& f : kept[i]) fluents_of[f.prop].push_back({i, f.start, f.end});
  }
  struct Unit {
    std::vector<PropId> props;
    double fluents_per_trace = 0;
    std::size_t traces = 0;  // that hold it
  };
  std::map<std::vector<Interval>, Unit> by_fluents;
  for (const auto& [p, list] : fluents_of) {
    Unit& u = by_fluents[list];
    u.props.push_back(p);
    std::set<std::size_t> traces;
    for (const Interval& f : list) traces.insert(std::get<0>(f));
    // Fluents split by a one-step gap count as one: a bump (the agent
    // touches the enemy, bounces, touches again) is not a flicker.
    constexpr std::int32_t kBumpSteps = 1;
    std::size_t fluents = 0;
    for (std::size_t k = 0; k < list.size(); ++k) {
      const bool bump = k > 0 && std::get<0>(list[k]) == std::get<0>(list[k - 1]) &&
                        std::get<1>(list[k]) - std::get<2>(list[k - 1]) <= kBumpSteps;
      if (!bump) ++fluents;
    }
    u.fluents_per_trace = static_cast<double>(fluents) / static_cast<double>(traces.size());
    u.traces = traces.size();
  }
  std::vector<Unit> units;
  for (auto& [k, u] : by_fluents) units.push_back(std::move(u));
  // Least stable first, then the least shared; the map order breaks ties,
  // so the order is deterministic.
  std::stable_sort(units.begin(), units.end(), [](const Unit& a, const Unit& b) {
    if (a.fluents_per_trace != b.fluents_per_trace) return a.fluents_per_trace > b.fluents_per_trace;
    return a.traces < b.traces;
  });
  std::set<PropId> alive;
  for (const Unit& u : units) alive.insert(u.props.begin(), u.props.end());
  std::size_t covered = 0;
  std::vector<Pmts> paths = projected_paths(kept, lengths, alive, &covered);
  const bool contacts_only = !outcome.empty() && generalize;
  for (const Unit& u : units) {
    if (contacts_only) {
      if (std::all_of(u.props.begin(), u.props.end(), [&](PropId p) { return contacts.count(p) > 0; })) continue;
    } else if (paths.size() <= 1) {
      break;
    }
    if (std::any_of(u.props.begin(), u.props.end(), [&](PropId p) { return outcome.count(p) > 0; })) continue;
    std::set<PropId> fewer = alive;
    for (PropId p : u.props) fewer.erase(p);
    std::size_t still = 0;
    auto next = projected_paths(kept, lengths, fewer, &still);
    // A proposition some trace cannot do without stays: every trace keeps
    // a path, so the machine still describes all of them.
    if (still < covered) continue;
    alive = std::move(fewer);
    paths = std::move(next);
  }
  return paths;
}

// The verb's outcome, `outcome`: the contacts at least `fraction` of the
// traces end with (both arrivals of meet, the catch of intercept) — a
// fraction, not all, so that one trace that goes on after the verb (a robot
// success stored whole) does not erase it. Returns each trace up to the
// first step at which all of them hold (a trace where they never do stays
// whole): the verb is done there, and what follows (the agent bouncing at
// the place) would only make the machine demand the same dwell of every
// trace. The consistency step keeps the
// outcome: meet's demonstrations arrive in either order, and dropping one
// arrival was what made its paths agree — the machine then recognized "the
// other reached the place" alone.
std::vector<FluentTrace> until_outcome(const std::vector<FluentTrace>& traces, const SymbolTable& symbols,
                                       double fraction, std::set<PropId>& outcome) {
  std::vector<std::int32_t> lengths;
  for (const FluentTrace& t : traces) lengths.push_back(std::max(t.length, trace_length(t.fluents)));
  std::map<PropId, std::size_t> ending;  // contact → traces that end holding it
  for (std::size_t i = 0; i < traces.size(); ++i) {
    std::set<PropId> last;
    for (const Fluent& f : traces[i].fluents) {
      if (f.end >= lengths[i] && as_contact(symbols.name(f.prop))) last.insert(f.prop);
    }
    for (PropId p : last) ++ending[p];
  }
  outcome.clear();
  const double need = std::max(1.0, fraction * static_cast<double>(traces.size()));
  for (const auto& [p, n] : ending) {
    if (static_cast<double>(n) >= need - 1e-9) outcome.insert(p);
  }
  if (outcome.empty()) return traces;
  std::vector<FluentTrace> out;
  for (std::size_t i = 0; i < traces.size(); ++i) {
    std::int32_t done = lengths[i] - 1;
    for (std::int32_t t = 0; t < lengths[i]; ++t) {
      std::size_t holding = 0;
      for (const Fluent& f : traces[i].fluents) holding += outcome.count(f.prop) && f.start <= t && t < f.end;
      if (holding == outcome.size()) {
        done = t;
        break;
      }
    }
    FluentTrace cut;
    cut.length = done + 1;
    for (Fluent f : traces[i].fluents) {
      if (f.start > done) continue;
      f.end = std::min(f.end, done + 1);
      cut.fluents.push_back(f);
    }
    out.push_back(std::move(cut));
  }
  return out;
}

// A path that ends in the whole outcome ends in the outcome alone: the verb
// is done when its contacts hold, whatever else held at that step (go_via's
// agent moving away from the waypoint as it reached the place, which
// generated scenarios do not repeat), and closed_paths leaves that stage
// open. `end` is the outcome as a state. Paths that become equal merge.
std::vector<Pmts> outcome_ends(std::vector<Pmts> paths, const State& end) {
  std::vector<Pmts> out;
  for (Pmts& p : paths) {
    if (!p.empty() && p.back().is_superset_of(end)) p.back() = end;
    add_most_general(out, std::move(p));
  }
  return out;
}

std::set<PropId> contacts_of(const std::vector<std::vector<Fluent>>& kept, const SymbolTable& symbols) {
  std::set<PropId> out;
  for (const auto& k : kept) {
    for (const Fluent& f : k) {
      if (as_contact(symbols.name(f.prop))) out.insert(f.prop);
    }
  }
  return out;
}

// Closes every stage over the paths' contacts: a stage's label gets, for
// each contact the paths mention and the stage does not hold, its negated
// literal ("the leader at the place and the agent not"). A wait (empty
// stage) stays open, and so does a last stage that is `open_end` (the
// outcome alone, see outcome_ends; null: none): the verb is done when its
// outcome holds, whatever else is touching then — go_via's agent reaching
// a place that overlaps the waypoint while still on the waypoint. Closing
// over every proposition was tried: a stage then also demanded that the
// agent not face the place, and recall fell (recognize-eval F1, follow
// 0.62 → 0.39 at k = 2, meet 0.82 → 0.73 at k = 6).
std::vector<Pmts> closed_paths(const std::vector<Pmts>& paths, const SymbolTable& symbols,
                               const State* open_end) {
  std::set<PropId> alphabet;
  for (const Pmts& p : paths) {
    for (const State& s : p) {
      for (PropId q : s.props()) {
        if (as_contact(symbols.name(q))) alphabet.insert(q);
      }
    }
  }
  std::vector<Pmts> out;
  for (const Pmts& p : paths) {
    Pmts closed;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const State& s = p[i];
      if (s.empty() || (open_end != nullptr && i + 1 == p.size() && s == *open_end)) {
        closed.push_back(s);
        continue;
      }
      std::vector<PropId> literals = s.props();
      for (PropId q : alphabet) {
        if (!s.contains(q)) literals.push_back(negated(q));
      }
      closed.push_back(State(std::move(literals)));
    }
    out.push_back(std::move(closed));
  }
  return out;
}

}  // namespace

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

Vfsm learn_core_vfsm(const std::vector<Pmts>& traces) {
  std::vector<Pmts> paths;
  for (const Pmts& t : traces) add_most_general(paths, normalise(t));
  return Vfsm::from_paths(paths);
}

SignatureVfsm learn_signature_vfsm(const std::vector<FluentTrace>& given,
                                   const SymbolTable& symbols,
                                   const SignatureVfsmOptions& options) {
  SignatureVfsm result;
  std::set<PropId> outcome;
  const std::vector<FluentTrace> traces =
      options.consistent ? until_outcome(given, symbols, options.fraction, outcome) : given;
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
  // Support of a token: the number of traces that hold it (twin tokens
  // excluded), for TokenSupport::kTraces.
  std::map<TokenKey, std::int32_t> support;
  if (options.support == TokenSupport::kTraces) {
    TwinTokens twin(symbols);
    for (const QualitativeSequence& q : seqs) {
      for (TokenKey k : std::set<TokenKey>(q.tokens.begin(), q.tokens.end())) {
        if (!twin(k)) ++support[k];
      }
    }
  }
  // Support of a proposition: the traces that hold it. With kTraces, a
  // proposition seen in the fraction is kept even when no token of it is:
  // an Allen token pins a relation between two fluents, and verbs with
  // interchangeable orders (meet: either arrives first) split every token
  // of a shared proposition between relations.
  std::map<PropId, std::int32_t> prop_support;
  for (const FluentTrace& t : traces) {
    std::set<PropId> in;
    for (const Fluent& f : t.fluents) in.insert(f.prop);
    for (PropId p : in) ++prop_support[p];
  }
  const double count = static_cast<double>(sig.count());
  for (double fraction = options.fraction;; fraction /= 2) {
    // Below one trace's worth the fraction keeps every token: the last try.
    const bool last = fraction * count <= 1.0;
    const double need = last ? 1.0 : fraction * count;
    std::set<std::uint32_t> surviving;  // uids, for kSignatureWeight
    for (const auto& tok : sig.tokens()) {
      if (tok.weight >= need - 1e-9) surviving.insert(tok.uid);
    }
    auto survives = [&](std::size_t i, std::size_t t) {
      if (options.support == TokenSupport::kSignatureWeight) return surviving.count(sig.rows()[i][t]) > 0;
      const auto it = support.find(seqs[i].tokens[t]);
      return it != support.end() && it->second >= need - 1e-9;
    };
    std::vector<std::vector<Fluent>> kept(traces.size());
    std::vector<std::int32_t> lengths(traces.size());
    for (std::size_t i = 0; i < traces.size(); ++i) {
      std::vector<std::uint8_t> keep(traces[i].fluents.size(), 0);
      for (std::size_t t = 0; t < seqs[i].size(); ++t) {
        if (survives(i, t)) {
          keep[seqs[i].sources[t].first] = 1;
          keep[seqs[i].sources[t].second] = 1;
        }
      }
      for (std::size_t f = 0; f < keep.size(); ++f) {
        if (options.support == TokenSupport::kTraces && prop_support[traces[i].fluents[f].prop] >= need - 1e-9) {
          keep[f] = 1;
        }
        if (keep[f]) kept[i].push_back(traces[i].fluents[f]);
      }
      lengths[i] = traces[i].length;
    }
    std::set<PropId> all;
    for (const auto& k : kept) {
      for (const Fluent& f : k) all.insert(f.prop);
    }
    std::vector<Pmts> paths = options.consistent
                                  ? consistent_paths(kept, lengths, outcome, contacts_of(kept, symbols),
                                                     options.generalize)
                                  : projected_paths(kept, lengths, all);
    if (!paths.empty()) {
      const bool outcome_end = !outcome.empty() && options.generalize;
      const State end(std::vector<PropId>(outcome.begin(), outcome.end()));
      if (outcome_end) paths = outcome_ends(std::move(paths), end);
      if (options.closed) paths = closed_paths(paths, symbols, outcome_end ? &end : nullptr);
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
      for (PropId p : e.label.props()) label.push_back(literal_name(symbols, p));
      std::sort(label.begin(), label.end());
      edges.push_back({{"from", a}, {"to", e.to}, {"label", label}});
    }
  }
  nlohmann::json j = {{"format", "verbd.vfsm/1"},
                      {"nodes", out_.size()},
                      {"terminal", terminals},
                      {"edges", std::move(edges)}};
  if (has_stage_stats()) {
    nlohmann::json stages = nlohmann::json::array();
    for (NodeId a = 0; a < stages_.size(); ++a) {
      if (stages_[a].steps == 0) continue;
      nlohmann::json share = nlohmann::json::object();
      for (const auto& [p, v] : stages_[a].share) share[symbols.name(p)] = v;
      stages.push_back({{"node", a}, {"steps", stages_[a].steps}, {"share", std::move(share)}});
    }
    j["stages"] = std::move(stages);
  }
  if (!orders_.empty()) {
    nlohmann::json before = nlohmann::json::array();
    for (const auto& [a, b] : orders_) before.push_back({symbols.name(a), symbols.name(b)});
    j["before"] = std::move(before);
  }
  return j;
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
      for (const auto& p : edges[k].at("label")) label.push_back(intern_literal(symbols, p.get<std::string>()));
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
    if (j.contains("before")) {
      for (const auto& pair : j.at("before")) {
        if (!pair.is_array() || pair.size() != 2) return Error{"each entry must be a pair [a, b]", "before"};
        m.orders_.emplace_back(symbols.intern(pair[0].get<std::string>()), symbols.intern(pair[1].get<std::string>()));
      }
    }
    if (j.contains("stages")) {
      const auto& stages = j.at("stages");
      for (std::size_t k = 0; k < stages.size(); ++k) {
        const std::string where = "stages[" + std::to_string(k) + "]";
        const auto node = stages[k].at("node").get<std::size_t>();
        if (node >= n) return Error{"node out of range", where};
        StageStats& st = m.stages_[node];
        st.steps = stages[k].at("steps").get<std::int64_t>();
        if (st.steps < 0) return Error{"steps must not be negative", where};
        st.share.clear();
        for (const auto& [name, v] : stages[k].at("share").items()) {
          const double x = v.get<double>();
          if (!(x > 0 && x <= 1)) return Error{"a share must be in (0, 1]", where + ".share." + name};
          st.share.emplace_back(symbols.intern(name), x);
        }
        std::sort(st.share.begin(), st.share.end());
      }
    }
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
      for (PropId p : e.label.props()) label.push_back(literal_name(symbols, p));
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
