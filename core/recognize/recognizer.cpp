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

std::shared_ptr<const StreamingRecognizer::Program> StreamingRecognizer::compile(const Vfsm* positive,
                                                                                const Vfsm* negative) {
  auto program = std::make_shared<Program>();
  program->alphabet = LabelAlphabet({positive, negative});
  if (positive) program->positive = CompiledVfsm(*positive, program->alphabet);
  if (negative) program->negative = CompiledVfsm(*negative, program->alphabet);
  return program;
}

std::size_t StreamingRecognizer::state_bytes(const Program& program) {
  // Track: start and next (int64), active and touched (reserved to the node count).
  const std::size_t per_node = 2 * sizeof(std::int64_t) + 2 * sizeof(NodeId);
  const std::size_t nodes = program.positive.node_count() + program.negative.node_count();
  return sizeof(StreamingRecognizer) + nodes * per_node + 2 * program.alphabet.words() * sizeof(std::uint64_t);
}

StreamingRecognizer::StreamingRecognizer(const Vfsm* positive, const Vfsm* negative)
    : StreamingRecognizer(compile(positive, negative), positive, negative) {}

StreamingRecognizer::StreamingRecognizer(std::shared_ptr<const Program> program, const Vfsm* positive,
                                         const Vfsm* negative)
    : program_(program ? std::move(program) : compile(positive, negative)) {
  init(pos_, positive, &program_->positive);
  init(neg_, negative, &program_->negative);
  bits_.assign(program_->alphabet.words(), 0);
  last_bits_.assign(program_->alphabet.words(), 0);
}

void StreamingRecognizer::init(Track& t, const Vfsm* m, const CompiledVfsm* c) {
  t.machine = m;
  if (!m) return;
  t.compiled = c;
  t.start.assign(c->node_count(), -1);
  t.next.assign(c->node_count(), -1);
  t.active.reserve(c->node_count());
  t.touched.reserve(c->node_count());
}

// One step of a machine on the encoded state `bits`. Returns whether its
// terminal is active afterwards; `started` tells whether a run left the
// start node at this step, `changed` whether any node's run changed. Costs
// O(edges of the start and of the active nodes): only they are visited,
// and a label is tested only when an edge needs it.
bool StreamingRecognizer::advance(Track& t, const std::uint64_t* bits, std::int64_t step, bool& started,
                                  bool& changed, const std::vector<NodeId>* under_way) {
  started = false;
  changed = false;
  if (!t.machine) return false;
  const CompiledVfsm& m = *t.compiled;
  std::int64_t* next = t.next.data();
  std::int64_t* cur = t.start.data();
  t.touched.clear();
  // The earliest run reaching a node wins. No edge enters the start (the
  // machine is acyclic), so it is never reached.
  auto reach = [&](NodeId to, std::int64_t run) {
    if (next[to] < 0) {
      next[to] = run;
      t.touched.push_back(to);
    } else if (run < next[to]) {
      next[to] = run;
    }
  };
  // The start node: always active, its runs begin now.
  for (const auto& e : m.out_edges(Vfsm::kStart)) {
    if (m.holds(e.label, bits)) reach(e.to, step);
  }
  if (under_way) {
    for (NodeId a : *under_way) reach(a, step);
  }
  for (NodeId a : t.active) {
    const std::int64_t run = cur[a];
    for (std::uint32_t l : m.in_labels(a)) {
      if (m.holds(l, bits)) {
        reach(a, run);
        break;
      }
    }
    for (const auto& e : m.out_edges(a)) {
      if (m.holds(e.label, bits)) reach(e.to, run);
    }
  }
  // A run began now when some node carries this step and no earlier run.
  for (const auto& e : m.out_edges(Vfsm::kStart)) {
    if (next[e.to] == step) started = true;
  }
  // The same node set with the same runs: equal sizes and every touched
  // node kept its run (so it was active before).
  changed = t.touched.size() != t.active.size();
  for (NodeId a : t.touched) {
    if (cur[a] != next[a]) changed = true;
  }
  for (NodeId a : t.active) cur[a] = -1;
  bool terminal = false;
  for (NodeId a : t.touched) {
    cur[a] = next[a];
    next[a] = -1;
    if (m.is_terminal(a)) terminal = true;
  }
  std::swap(t.active, t.touched);
  return terminal;
}

void StreamingRecognizer::end_runs_until(Track& t, std::int64_t step) {
  std::erase_if(t.active, [&](NodeId a) {
    if (t.start[a] > step || t.compiled->is_terminal(a)) return false;
    t.start[a] = -1;
    return true;
  });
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
  for (NodeId a : pos_.active) best = std::min(best, pos_.machine->distance_to_accept(a));
  return best;
}

void StreamingRecognizer::push(const State& state, std::vector<RecognitionEvent>& events) {
  push_from(state, events, nullptr);
}

void StreamingRecognizer::push_from(const State& state, std::vector<RecognitionEvent>& events,
                                    const std::vector<NodeId>* under_way) {
  using Kind = RecognitionEvent::Kind;
  const std::int64_t step = step_++;
  program_->alphabet.encode(state, bits_.data());
  // After a step that changed no run and reached no terminal, the same state
  // again changes nothing: every node the start reaches is already active
  // with an earlier run, so no run, event or flag differs.
  if (settled_) {
    bool same = true;
    for (std::size_t w = 0; w < bits_.size(); ++w) same = same && bits_[w] == last_bits_[w];
    if (same) return;
  }
  std::swap(bits_, last_bits_);
  // A terminal active before this step that is active after it held on its
  // in-label: the same occurrence going on (the agent still at the place),
  // not a new one.
  auto terminal_active = [](const Track& t) {
    return t.machine && std::any_of(t.active.begin(), t.active.end(),
                                    [&](NodeId a) { return t.compiled->is_terminal(a); });
  };
  const bool pos_held = terminal_active(pos_), neg_held = terminal_active(neg_);
  bool pos_started = false, neg_started = false, pos_changed = false, neg_changed = false;
  const bool pos_term = advance(pos_, last_bits_.data(), step, pos_started, pos_changed, under_way);
  const bool neg_term = advance(neg_, last_bits_.data(), step, neg_started, neg_changed);
  settled_ = !pos_term && !neg_term && !pos_changed && !neg_changed;
  violated_now_ = neg_term;
  accepted_now_ = pos_term && !neg_term;
  auto terminal_start = [](const Track& t) {
    std::int64_t s = -1;
    for (NodeId a : t.active) {
      if (t.compiled->is_terminal(a)) s = s < 0 ? t.start[a] : std::min(s, t.start[a]);
    }
    return s;
  };
  if (pos_started) events.push_back({Kind::kStarted, step, step, 0, 0, 0});
  if (neg_term && !neg_held) {
    events.push_back({Kind::kViolated, step, terminal_start(neg_), 0, 0, 0});
    end_runs_until(neg_, step);
  }
  if (pos_term) {
    if (!pos_held) {
      if (!neg_term) events.push_back({Kind::kAccepted, step, terminal_start(pos_), 0, 0, 0});
      end_runs_until(pos_, step);
    }
    last_stage_ = 0;
    last_distance_ = -1;
    return;
  }
  if (!pos_.machine || !progress_) return;
  // Progress: the most advanced run, reported when it changes.
  std::int32_t stage = 0;
  for (NodeId a : pos_.active) stage = std::max(stage, pos_.compiled->level(a));
  const std::int32_t distance = heuristic();
  if (stage != last_stage_ || distance != last_distance_) {
    if (stage > 0) {
      events.push_back({Kind::kProgress, step, 0, stage, pos_.machine->depth(), distance});
    }
    last_stage_ = stage;
    last_distance_ = distance;
  }
}

void StreamingRecognizer::push_under_way(const State& state, std::vector<RecognitionEvent>& events) {
  std::vector<NodeId> stages;
  if (pos_.machine && step_ == 0) {
    const Vfsm& m = *pos_.machine;
    for (NodeId a = 0; a < m.node_count(); ++a) {
      for (const Vfsm::Edge& e : m.out_edges(a)) {
        if (e.label.empty() || m.is_terminal(e.to) || !state.satisfies(e.label)) continue;
        if (std::find(stages.begin(), stages.end(), e.to) == stages.end()) stages.push_back(e.to);
      }
    }
  }
  push_from(state, events, &stages);
}

Recognition recognize(const Pmts& trace, const Vfsm& positive, const Vfsm* negative,
                      std::shared_ptr<const StreamingRecognizer::Program> program) {
  if (!program) program = StreamingRecognizer::compile(&positive, negative);
  StreamingRecognizer r(std::move(program), &positive, negative);
  r.progress_ = false;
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
