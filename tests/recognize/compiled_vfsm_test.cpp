// The compiled machine form: encoding, label tests, and — against a direct
// transcription of the recognition semantics over the Vfsm itself (the
// implementation before compilation) — every event, flag, node set and
// heuristic value of the StreamingRecognizer, step by step, on random
// machines and traces with repeated states (which the recognizer skips).
#include "core/recognize/compiled_vfsm.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "core/qual/random.h"
#include "core/recognize/recognizer.h"

namespace verbd {
namespace {

// The semantics of recognizer.h, written over Vfsm labels with
// State::is_superset_of and no shortcuts.
class ReferenceRecognizer {
 public:
  ReferenceRecognizer(const Vfsm* positive, const Vfsm* negative) {
    init(pos_, positive);
    init(neg_, negative);
  }

  void push(const State& s, std::vector<RecognitionEvent>& events) {
    using Kind = RecognitionEvent::Kind;
    const std::int64_t step = step_++;
    const bool pos_held = terminal_start(pos_) >= 0, neg_held = terminal_start(neg_) >= 0;
    bool pos_started = false, neg_started = false;
    const bool pos_term = advance(pos_, s, step, pos_started);
    const bool neg_term = advance(neg_, s, step, neg_started);
    violated_now = neg_term;
    accepted_now = pos_term && !neg_term;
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
    if (!pos_.machine) return;
    std::int32_t stage = 0;
    for (NodeId a = 1; a < pos_.start.size(); ++a) {
      if (pos_.start[a] >= 0) stage = std::max(stage, pos_.level[a]);
    }
    const std::int32_t distance = heuristic();
    if (stage != last_stage_ || distance != last_distance_) {
      if (stage > 0) events.push_back({Kind::kProgress, step, 0, stage, pos_.machine->depth(), distance});
      last_stage_ = stage;
      last_distance_ = distance;
    }
  }

  std::int32_t heuristic() const {
    if (violated_now || !pos_.machine) return Vfsm::kUnreachable;
    std::int32_t best = pos_.machine->distance_to_accept(Vfsm::kStart);
    for (NodeId a = 1; a < pos_.start.size(); ++a) {
      if (pos_.start[a] >= 0) best = std::min(best, pos_.machine->distance_to_accept(a));
    }
    return best;
  }
  std::vector<NodeId> positive_nodes() const { return active(pos_); }
  std::vector<NodeId> negative_nodes() const { return active(neg_); }

  bool violated_now = false;
  bool accepted_now = false;

 private:
  struct Track {
    const Vfsm* machine = nullptr;
    std::vector<std::int64_t> start;
    std::vector<std::int32_t> level;
  };
  static void init(Track& t, const Vfsm* m) {
    t.machine = m;
    if (!m) return;
    t.start.assign(m->node_count(), -1);
    t.level.assign(m->node_count(), -1);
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
  static bool advance(Track& t, const State& s, std::int64_t step, bool& started) {
    started = false;
    if (!t.machine) return false;
    const Vfsm& m = *t.machine;
    std::vector<std::int64_t> next(m.node_count(), -1);
    for (NodeId a = 0; a < m.node_count(); ++a) {
      if (a != Vfsm::kStart && t.start[a] < 0) continue;
      const std::int64_t run = a == Vfsm::kStart ? step : t.start[a];
      auto reach = [&](NodeId n) { next[n] = next[n] < 0 ? run : std::min(next[n], run); };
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
    for (const auto& e : m.out_edges(Vfsm::kStart)) {
      if (next[e.to] == step) started = true;
    }
    t.start = std::move(next);
    t.start[Vfsm::kStart] = -1;
    bool terminal = false;
    for (NodeId a = 0; a < m.node_count(); ++a) {
      if (m.is_terminal(a) && t.start[a] >= 0) terminal = true;
    }
    return terminal;
  }
  static std::int64_t terminal_start(const Track& t) {
    std::int64_t s = -1;
    for (NodeId a = 0; a < t.start.size(); ++a) {
      if (t.machine->is_terminal(a) && t.start[a] >= 0) s = s < 0 ? t.start[a] : std::min(s, t.start[a]);
    }
    return s;
  }
  static void end_runs_until(Track& t, std::int64_t step) {
    for (NodeId a = 0; a < t.start.size(); ++a) {
      if (!t.machine->is_terminal(a) && t.start[a] >= 0 && t.start[a] <= step) t.start[a] = -1;
    }
  }
  static std::vector<NodeId> active(const Track& t) {
    std::vector<NodeId> out;
    if (!t.machine) return out;
    out.push_back(Vfsm::kStart);
    for (NodeId a = 1; a < t.start.size(); ++a) {
      if (t.start[a] >= 0) out.push_back(a);
    }
    return out;
  }

  Track pos_, neg_;
  std::int64_t step_ = 0;
  std::int32_t last_stage_ = 0;
  std::int32_t last_distance_ = -1;
};

class CompiledVfsmTest : public ::testing::Test {
 protected:
  // n propositions P0..P{n-1}, interned after some unrelated ones so that
  // ids do not start at 0.
  void SetUp() override {
    for (int i = 0; i < 5; ++i) symbols.intern("Unrelated" + std::to_string(i) + "(x,y)");
    for (int i = 0; i < 150; ++i) props.push_back(symbols.intern("P" + std::to_string(i) + "(a,b)"));
  }
  State random_state(Rng& rng, std::size_t universe, std::uint64_t one_in) {
    std::vector<PropId> s;
    for (std::size_t k = 0; k < universe; ++k) {
      if (rng.below(one_in) == 0) s.push_back(props[k]);
    }
    return State(s);
  }
  // Random chains over the first `universe` propositions; labels of 0–3
  // propositions (so some are empty and hold in every state).
  Vfsm random_machine(Rng& rng, std::size_t universe, int chains, int length) {
    std::vector<Pmts> paths;
    for (int c = 0; c < chains; ++c) {
      Pmts p;
      for (int k = 0; k < length; ++k) {
        std::vector<PropId> s;
        const auto n = rng.below(4);
        for (std::uint64_t i = 0; i < n; ++i) s.push_back(props[rng.below(universe)]);
        p.emplace_back(s);
      }
      paths.push_back(p);
    }
    return Vfsm::from_paths(paths);
  }
  // A trace whose states often repeat the previous one, sometimes for long.
  Pmts random_trace(Rng& rng, std::size_t universe, std::size_t steps, std::uint64_t one_in) {
    Pmts t;
    while (t.size() < steps) {
      const State s = random_state(rng, universe, one_in);
      const auto repeat = rng.below(3) == 0 ? 1 + rng.below(6) : 1;
      for (std::uint64_t r = 0; r < repeat && t.size() < steps; ++r) t.push_back(s);
    }
    return t;
  }
  SymbolTable symbols;
  std::vector<PropId> props;
};

TEST_F(CompiledVfsmTest, AlphabetIsTheUnionOfTheLabelsAndEncodingDropsOtherPropositions) {
  const Vfsm a = Vfsm::from_paths({{State({props[3], props[7]}), State({props[1]})}});
  const Vfsm b = Vfsm::from_paths({{State({props[7], props[100]})}});
  const LabelAlphabet alpha({&a, nullptr, &b});
  EXPECT_EQ(alpha.size(), 4u);
  EXPECT_EQ(alpha.words(), 1u);
  EXPECT_EQ(alpha.bit(props[1]), 0);  // numbered in id order
  EXPECT_EQ(alpha.bit(props[3]), 1);
  EXPECT_EQ(alpha.bit(props[7]), 2);
  EXPECT_EQ(alpha.bit(props[100]), 3);
  EXPECT_EQ(alpha.bit(props[2]), -1);
  EXPECT_EQ(alpha.bit(props[149]), -1);  // beyond the largest mentioned id
  std::uint64_t bits = ~std::uint64_t{0};
  alpha.encode(State({props[0], props[3], props[100], props[149]}), &bits);
  EXPECT_EQ(bits, 0b1010u);
  EXPECT_EQ(LabelAlphabet().words(), 0u);
}

TEST_F(CompiledVfsmTest, LabelsHoldExactlyOnSupersetsAcrossSeveralWords) {
  Rng rng(7);
  for (std::size_t universe : {5u, 64u, 150u}) {
    const Vfsm m = random_machine(rng, universe, 6, 8);
    const LabelAlphabet alpha({&m});
    const CompiledVfsm c(m, alpha);
    ASSERT_EQ(c.node_count(), m.node_count());
    std::vector<std::uint64_t> bits(alpha.words());
    for (int trial = 0; trial < 200; ++trial) {
      const State s = random_state(rng, universe, 2);
      alpha.encode(s, bits.data());
      for (NodeId n = 0; n < m.node_count(); ++n) {
        const auto edges = c.out_edges(n);
        ASSERT_EQ(edges.size(), m.out_edges(n).size());
        for (std::size_t k = 0; k < edges.size(); ++k) {
          EXPECT_EQ(edges[k].to, m.out_edges(n)[k].to);
          EXPECT_EQ(c.holds(edges[k].label, bits.data()), s.is_superset_of(m.out_edges(n)[k].label));
        }
        bool any_in = false;
        for (const State& l : m.in_labels(n)) any_in = any_in || s.is_superset_of(l);
        bool any_compiled = false;
        for (std::uint32_t l : c.in_labels(n)) any_compiled = any_compiled || c.holds(l, bits.data());
        EXPECT_EQ(any_compiled, n != Vfsm::kStart && any_in);
        EXPECT_EQ(c.is_terminal(n), m.is_terminal(n));
      }
    }
  }
}

TEST_F(CompiledVfsmTest, DistinctLabelsAreSharedBetweenEdges) {
  // Two chains that share their second label: one distinct label for both.
  const Vfsm m = Vfsm::from_paths({{State({props[0]}), State({props[2]})}, {State({props[1]}), State({props[2]})}});
  const CompiledVfsm c(m, LabelAlphabet({&m}));
  EXPECT_EQ(m.edge_count(), 4u);
  EXPECT_EQ(c.label_count(), 3u);
}

TEST_F(CompiledVfsmTest, StreamingRecognizerMatchesTheReferenceSemanticsStepByStep) {
  Rng rng(2026);
  int accepted = 0, violated = 0;
  for (int round = 0; round < 60; ++round) {
    const std::size_t universe = round % 3 == 0 ? 100 : 6;
    const std::uint64_t one_in = universe > 64 ? 3 : 2;
    const Vfsm pos = random_machine(rng, universe, 1 + static_cast<int>(rng.below(4)), 1 + static_cast<int>(rng.below(5)));
    const Vfsm neg = random_machine(rng, universe, 1 + static_cast<int>(rng.below(3)), 1 + static_cast<int>(rng.below(4)));
    const bool with_negative = round % 4 != 1;
    const Vfsm* negative = with_negative ? &neg : nullptr;
    const Pmts trace = random_trace(rng, universe, 300, one_in);
    StreamingRecognizer fast(&pos, negative);
    ReferenceRecognizer ref(&pos, negative);
    for (std::size_t t = 0; t < trace.size(); ++t) {
      std::vector<RecognitionEvent> got, want;
      fast.push(trace[t], got);
      ref.push(trace[t], want);
      ASSERT_EQ(got, want) << "round " << round << " step " << t;
      ASSERT_EQ(fast.accepted_now(), ref.accepted_now) << "round " << round << " step " << t;
      ASSERT_EQ(fast.violated_now(), ref.violated_now) << "round " << round << " step " << t;
      ASSERT_EQ(fast.heuristic(), ref.heuristic()) << "round " << round << " step " << t;
      ASSERT_EQ(fast.positive_nodes(), ref.positive_nodes()) << "round " << round << " step " << t;
      ASSERT_EQ(fast.negative_nodes(), ref.negative_nodes()) << "round " << round << " step " << t;
      accepted += fast.accepted_now();
      violated += fast.violated_now();
    }
    // A copy continues exactly like the original (planners copy recognizers).
    StreamingRecognizer copy = fast;
    std::vector<RecognitionEvent> a, b;
    for (std::size_t t = 0; t < 50; ++t) {
      fast.push(trace[t], a);
      copy.push(trace[t], b);
    }
    EXPECT_EQ(a, b);
  }
  // The random cases exercise both outcomes, not just quiet traces.
  EXPECT_GT(accepted, 50);
  EXPECT_GT(violated, 50);
}

}  // namespace
}  // namespace verbd
