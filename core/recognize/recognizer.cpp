#include "core/recognize/recognizer.h"

#include <algorithm>
#include <set>

namespace verbd {

std::string_view event_name(RecognitionEvent::Kind k) {
  switch (k) {
    case RecognitionEvent::Kind::kStarted: return "started";
    case RecognitionEvent::Kind::kProgress: return "progress";
    case RecognitionEvent::Kind::kAccepted: return "accepted";
    case RecognitionEvent::Kind::kViolated: return "violated";
  }
  return "?";
}

StreamingRecognizer::StreamingRecognizer(const Vfsm* positive, const Vfsm* negative) {
  init(pos_, positive);
  init(neg_, negative);
}

void StreamingRecognizer::init(Track& t, const Vfsm* m) {
  t.machine = m;
  if (!m) return;
  const std::size_t n = m->node_count();
  t.start.assign(n, -1);
  t.next.assign(n, -1);
  t.level.assign(n, -1);
  // Levels by breadth-first search from the start; visited once each.
  std::vector<NodeId> queue{Vfsm::kStart};
  t.level[Vfsm::kStart] = 0;
  for (std::size_t k = 0; k < queue.size(); ++k) {
    for (const auto& e : m->out_edges(queue[k])) {
      if (t.level[e.to] < 0) {
        t.level[e.to] = t.level[queue[k]] + 1;
        queue.push_back(e.to);
      }
    }
  }
}

// One step of a machine. Returns whether its terminal is active afterwards;
// `started` tells whether a run left the start node at this step.
bool StreamingRecognizer::advance(Track& t, const State& s, std::int64_t step, bool& started) {
  started = false;
  if (!t.machine) return false;
  const Vfsm& m = *t.machine;
  std::fill(t.next.begin(), t.next.end(), -1);
  bool terminal = false;
  for (NodeId a = 0; a < m.node_count(); ++a) {
    const bool active = a == Vfsm::kStart || t.start[a] >= 0;
    if (!active) continue;
    const std::int64_t run = a == Vfsm::kStart ? step : t.start[a];
    auto reach = [&](NodeId n) { t.next[n] = t.next[n] < 0 ? run : std::min(t.next[n], run); };
    if (a != Vfsm::kStart) {
      for (const State& label : m.in_labels(a)) {
        if (s.is_superset_of(label)) {
          reach(a);
          break;
        }
      }
    }
    for (const auto& e : m.out_edges(a)) {
      if (s.is_superset_of(e.label)) reach(e.to);
    }
  }
  // A run began now when some node carries this step and no earlier run.
  for (const auto& e : m.out_edges(Vfsm::kStart)) {
    if (t.next[e.to] == step) started = true;
  }
  std::swap(t.start, t.next);
  t.start[Vfsm::kStart] = -1;  // always active, carries no run
  for (NodeId a = 0; a < m.node_count(); ++a) {
    if (m.is_terminal(a) && t.start[a] >= 0) terminal = true;
  }
  return terminal;
}

void StreamingRecognizer::end_runs_until(Track& t, std::int64_t step) {
  for (auto& s : t.start) {
    if (s >= 0 && s <= step) s = -1;
  }
}

std::vector<NodeId> StreamingRecognizer::active_nodes(const Track& t) {
  std::vector<NodeId> out;
  if (!t.machine) return out;
  out.push_back(Vfsm::kStart);
  for (NodeId a = 1; a < t.start.size(); ++a) {
    if (t.start[a] >= 0) out.push_back(a);
  }
  return out;
}

std::int32_t StreamingRecognizer::heuristic() const {
  if (violated_now_ || !pos_.machine) return Vfsm::kUnreachable;
  std::int32_t best = pos_.machine->distance_to_accept(Vfsm::kStart);
  for (NodeId a = 1; a < pos_.start.size(); ++a) {
    if (pos_.start[a] >= 0) best = std::min(best, pos_.machine->distance_to_accept(a));
  }
  return best;
}

void StreamingRecognizer::push(const State& state, std::vector<RecognitionEvent>& events) {
  using Kind = RecognitionEvent::Kind;
  const std::int64_t step = step_++;
  bool pos_started = false, neg_started = false;
  const bool pos_term = advance(pos_, state, step, pos_started);
  const bool neg_term = advance(neg_, state, step, neg_started);
  violated_now_ = neg_term;
  accepted_now_ = pos_term && !neg_term;
  auto terminal_start = [](const Track& t) {
    std::int64_t s = -1;
    for (NodeId a = 0; a < t.start.size(); ++a) {
      if (t.machine->is_terminal(a) && t.start[a] >= 0) s = s < 0 ? t.start[a] : std::min(s, t.start[a]);
    }
    return s;
  };
  if (pos_started) events.push_back({Kind::kStarted, step, step, 0, 0, 0});
  if (neg_term) {
    events.push_back({Kind::kViolated, step, terminal_start(neg_), 0, 0, 0});
    end_runs_until(neg_, step);
  }
  if (pos_term) {
    if (!neg_term) events.push_back({Kind::kAccepted, step, terminal_start(pos_), 0, 0, 0});
    end_runs_until(pos_, step);
    last_stage_ = 0;
    last_distance_ = -1;
    return;
  }
  if (!pos_.machine) return;
  // Progress: the most advanced run, reported when it changes.
  std::int32_t stage = 0;
  for (NodeId a = 1; a < pos_.start.size(); ++a) {
    if (pos_.start[a] >= 0) stage = std::max(stage, pos_.level[a]);
  }
  const std::int32_t distance = heuristic();
  if (stage != last_stage_ || distance != last_distance_) {
    if (stage > 0) {
      events.push_back({Kind::kProgress, step, 0, stage, pos_.machine->depth(), distance});
    }
    last_stage_ = stage;
    last_distance_ = distance;
  }
}

Recognition recognize(const Pmts& trace, const Vfsm& positive, const Vfsm* negative) {
  StreamingRecognizer r(&positive, negative);
  Recognition out;
  std::vector<RecognitionEvent> events;
  for (const State& s : trace) {
    events.clear();
    r.push(s, events);
    for (const auto& e : events) {
      if (e.kind == RecognitionEvent::Kind::kAccepted) out.occurrences.push_back({e.start, e.step});
      if (e.kind == RecognitionEvent::Kind::kViolated) out.violations.push_back({e.start, e.step});
    }
  }
  return out;
}

std::vector<std::string> trace_objects(const Pmts& trace, const SymbolTable& symbols) {
  std::set<PropId> props;
  for (const State& s : trace) props.insert(s.props().begin(), s.props().end());
  std::set<std::string> objects;
  for (PropId p : props) {
    auto parsed = parse_proposition(symbols.name(p));
    if (!parsed) continue;
    for (const auto& a : parsed->args) {
      if (!a.empty()) objects.insert(a);
    }
  }
  return {objects.begin(), objects.end()};
}

Result<std::vector<RoleBinding>> candidate_bindings(const std::vector<std::string>& roles,
                                                    const std::vector<std::string>& objects,
                                                    std::size_t limit) {
  // Count first: n!/(n-r)! assignments.
  if (roles.size() > objects.size()) {
    return Error{"the trace mentions " + std::to_string(objects.size()) + " objects, fewer than the " +
                     std::to_string(roles.size()) + " roles",
                 "binding"};
  }
  double count = 1;
  for (std::size_t k = 0; k < roles.size(); ++k) count *= static_cast<double>(objects.size() - k);
  if (count > static_cast<double>(limit)) {
    return Error{"binding search would try " + std::to_string(static_cast<long long>(count)) +
                     " assignments of " + std::to_string(objects.size()) + " objects to " +
                     std::to_string(roles.size()) + " roles (limit " + std::to_string(limit) +
                     "): give a binding for some roles",
                 "binding"};
  }
  std::vector<RoleBinding> out;
  RoleBinding cur;
  std::vector<std::uint8_t> used(objects.size(), 0);
  auto rec = [&](auto&& self, std::size_t r) -> void {
    if (r == roles.size()) {
      out.push_back(cur);
      return;
    }
    for (std::size_t o = 0; o < objects.size(); ++o) {
      if (used[o]) continue;
      used[o] = 1;
      cur.emplace_back(roles[r], objects[o]);
      self(self, r + 1);
      cur.pop_back();
      used[o] = 0;
    }
  };
  rec(rec, 0);
  return out;
}

Pmts lift_trace(const Pmts& trace, const RoleBinding& binding, SymbolTable& symbols) {
  Pmts out;
  out.reserve(trace.size());
  std::vector<PropId> cache(symbols.size(), static_cast<PropId>(-1));
  for (const State& s : trace) {
    std::vector<PropId> props;
    props.reserve(s.size());
    for (PropId p : s.props()) {
      if (p >= cache.size()) cache.resize(p + 1, static_cast<PropId>(-1));
      if (cache[p] == static_cast<PropId>(-1)) {
        cache[p] = symbols.intern(lift_proposition(symbols.name(p), binding));
        if (cache.size() < symbols.size()) cache.resize(symbols.size(), static_cast<PropId>(-1));
      }
      props.push_back(cache[p]);
    }
    out.emplace_back(std::move(props));
  }
  return out;
}

}  // namespace verbd
