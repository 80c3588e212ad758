#include "core/recognize/recognizer.h"

#include <algorithm>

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
  // At most one run per node of both machines, one proposal per node (a
  // run going on) and edge; the two encoded states.
  const std::size_t nodes = program.positive.node_count() + program.negative.node_count();
  const std::size_t edges = program.positive.edge_count() + program.negative.edge_count();
  return sizeof(StreamingRecognizer) + (2 * nodes + edges) * sizeof(Run) +
         2 * program.alphabet.words() * sizeof(std::uint64_t);
}

std::size_t StreamingRecognizer::step_work(const Program& program) {
  std::size_t work = program.alphabet.words();
  for (const CompiledVfsm* m : {&program.positive, &program.negative}) {
    if (m->node_count() > 0) work += m->out_edges(Vfsm::kStart).size();
  }
  return work;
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
  if (m) t.compiled = c;
}

// One step of a machine on the encoded state `bits`. Returns whether its
// terminal is active afterwards; `started` tells whether a run left the
// start node at this step, `changed` whether any node's run changed. Costs
// O(edges of the start and of the active nodes) and the sort of the runs
// they propose: only they are visited, and a label is tested only when an
// edge needs it.
bool StreamingRecognizer::advance(Track& t, const std::uint64_t* bits, std::int64_t step, bool& started,
                                  bool& changed, const std::vector<NodeId>* under_way) {
  started = false;
  changed = false;
  if (!t.machine) return false;
  const CompiledVfsm& m = *t.compiled;
  std::vector<Run>& next = t.proposed.runs;
  next.clear();
  // The start node: always active, its runs begin now. No edge enters the
  // start (the machine is acyclic), so it is never reached.
  for (const auto& e : m.out_edges(Vfsm::kStart)) {
    if (m.holds(e.label, bits)) next.push_back({e.to, step});
  }
  if (under_way) {
    for (NodeId a : *under_way) next.push_back({a, step});
  }
  for (const Run& r : t.runs) {
    for (std::uint32_t l : m.in_labels(r.node)) {
      if (m.holds(l, bits)) {
        next.push_back(r);
        break;
      }
    }
    for (const auto& e : m.out_edges(r.node)) {
      if (m.holds(e.label, bits)) next.push_back({e.to, r.start});
    }
  }
  // A step proposes at most one run per node going on and per edge; grown
  // by push_back, the scratch may hold twice that: what state_bytes() counts
  // stays a bound on what is kept between steps.
  if (next.capacity() > m.node_count() + m.edge_count()) next.shrink_to_fit();
  // The earliest run reaching a node wins.
  std::sort(next.begin(), next.end(),
            [](const Run& x, const Run& y) { return x.node != y.node ? x.node < y.node : x.start < y.start; });
  next.erase(std::unique(next.begin(), next.end(), [](const Run& x, const Run& y) { return x.node == y.node; }),
             next.end());
  // A run began now when a node the start enters carries this step (no
  // earlier run): only a run proposed now can.
  if (std::any_of(next.begin(), next.end(), [&](const Run& r) { return r.start == step; })) {
    for (const auto& e : m.out_edges(Vfsm::kStart)) {
      const auto it =
          std::lower_bound(next.begin(), next.end(), e.to, [](const Run& r, NodeId n) { return r.node < n; });
      if (it != next.end() && it->node == e.to && it->start == step) {
        started = true;
        break;
      }
    }
  }
  changed = next != t.runs;
  if (changed) t.runs.assign(next.begin(), next.end());
  return std::any_of(t.runs.begin(), t.runs.end(), [&](const Run& r) { return m.is_terminal(r.node); });
}

void StreamingRecognizer::end_runs_until(Track& t, std::int64_t step) {
  std::erase_if(t.runs, [&](const Run& r) { return r.start <= step && !t.compiled->is_terminal(r.node); });
}

std::vector<NodeId> StreamingRecognizer::active_nodes(const Track& t) {
  std::vector<NodeId> out;
  if (!t.machine) return out;
  out.reserve(t.runs.size() + 1);
  out.push_back(Vfsm::kStart);
  for (const Run& r : t.runs) out.push_back(r.node);
  return out;
}

std::int32_t StreamingRecognizer::heuristic() const {
  if (violated_now_ || !pos_.machine) return Vfsm::kUnreachable;
  std::int32_t best = pos_.machine->distance_to_accept(Vfsm::kStart);
  for (const Run& r : pos_.runs) best = std::min(best, pos_.machine->distance_to_accept(r.node));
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
    return t.machine &&
           std::any_of(t.runs.begin(), t.runs.end(), [&](const Run& r) { return t.compiled->is_terminal(r.node); });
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
    for (const Run& r : t.runs) {
      if (t.compiled->is_terminal(r.node)) s = s < 0 ? r.start : std::min(s, r.start);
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
  for (const Run& r : pos_.runs) stage = std::max(stage, pos_.compiled->level(r.node));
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
