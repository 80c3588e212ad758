// Recognition semantics on hand-built machines and traces.
#include "core/recognize/recognizer.h"

#include <gtest/gtest.h>

#include "support/states.h"

namespace verbd {
namespace {

class RecognizerTest : public ::testing::Test {
 protected:
  State S(std::initializer_list<const char*> names) { return testing::state_of(symbols, names); }
  Vfsm chain(std::initializer_list<std::initializer_list<const char*>> states) {
    Pmts p;
    for (auto s : states) p.push_back(S(s));
    return Vfsm::from_paths({p});
  }
  SymbolTable symbols;
};

TEST_F(RecognizerTest, EdgesFireOnSupersetsAndNodesLoopWhileTheirLabelHolds) {
  const Vfsm pos = chain({{"A"}, {"B"}});
  // Step 1 leaves the start ({A,X} ⊇ {A}); A holds at 2; {A,B} ⊇ {B} at 3.
  const auto r = recognize({S({}), S({"A", "X"}), S({"A"}), S({"A", "B"}), S({})}, pos, nullptr);
  ASSERT_EQ(r.occurrences.size(), 1u);
  EXPECT_EQ(r.occurrences[0], (Occurrence{1, 3}));
  EXPECT_TRUE(r.violations.empty());
}

TEST_F(RecognizerTest, ARunDiesWhenItsSelfLoopBreaks) {
  const Vfsm pos = chain({{"A"}, {"B"}});
  EXPECT_TRUE(recognize({S({"A"}), S({}), S({"B"})}, pos, nullptr).occurrences.empty());
}

TEST_F(RecognizerTest, SeveralOccurrencesAndOneStartingMidTrace) {
  const Vfsm pos = chain({{"A"}, {"B"}});
  const auto r = recognize({S({}), S({}), S({"A"}), S({"B"}), S({}), S({"A"}), S({"B"})}, pos, nullptr);
  ASSERT_EQ(r.occurrences.size(), 2u);
  EXPECT_EQ(r.occurrences[0], (Occurrence{2, 3}));
  EXPECT_EQ(r.occurrences[1], (Occurrence{5, 6}));
}

TEST_F(RecognizerTest, AnOutcomeThatGoesOnHoldingIsOneOccurrence) {
  // "Touch the place": touching for three steps (the other propositions
  // changing under it) is one occurrence; touching again after letting go
  // is a second. A violation that goes on holding is reported once too.
  const Vfsm pos = chain({{"Touch"}});
  const auto r = recognize({S({"Near"}), S({"Touch", "X"}), S({"Touch", "Y"}), S({"Touch"}), S({}),
                            S({"Touch"})},
                           pos, nullptr);
  ASSERT_EQ(r.occurrences.size(), 2u);
  EXPECT_EQ(r.occurrences[0], (Occurrence{1, 1}));
  EXPECT_EQ(r.occurrences[1], (Occurrence{5, 5}));
  const Vfsm neg = chain({{"Left"}});
  const auto v = recognize({S({"Left"}), S({"Left", "X"}), S({"Touch"})}, pos, &neg);
  ASSERT_EQ(v.violations.size(), 1u);
  EXPECT_EQ(v.violations[0], (Occurrence{0, 0}));
  ASSERT_EQ(v.occurrences.size(), 1u);
  EXPECT_EQ(v.occurrences[0], (Occurrence{2, 2}));
}

TEST_F(RecognizerTest, TheEarliestRunGivesTheStart) {
  // A holds at 0, 1, 2: the start node's edge fires at each step, but the
  // run from step 0 is still alive at node A (its self-loop held), and the
  // earliest run wins: the occurrence spans 0..3.
  const Vfsm pos = chain({{"A"}, {"B"}});
  const auto r = recognize({S({"A"}), S({"A"}), S({"A"}), S({"B"})}, pos, nullptr);
  ASSERT_EQ(r.occurrences.size(), 1u);
  EXPECT_EQ(r.occurrences[0], (Occurrence{0, 3}));
  // Broken by a gap, the run restarts: A at 0, nothing at 1, A at 2.
  const auto g = recognize({S({"A"}), S({}), S({"A"}), S({"B"})}, pos, nullptr);
  ASSERT_EQ(g.occurrences.size(), 1u);
  EXPECT_EQ(g.occurrences[0], (Occurrence{2, 3}));
}

TEST_F(RecognizerTest, ViolationBeatsAcceptanceAtTheSameStep) {
  const Vfsm pos = chain({{"A"}, {"B"}});
  const Vfsm neg = chain({{"A"}, {"C"}});
  const auto v = recognize({S({"A"}), S({"C"})}, pos, &neg);
  EXPECT_TRUE(v.occurrences.empty());
  ASSERT_EQ(v.violations.size(), 1u);
  EXPECT_EQ(v.violations[0], (Occurrence{0, 1}));
  // Both terminals at once: a violation, no occurrence.
  const auto both = recognize({S({"A"}), S({"B", "C"})}, pos, &neg);
  EXPECT_TRUE(both.occurrences.empty());
  EXPECT_EQ(both.violations.size(), 1u);
  // Positive alone: accepted.
  const auto ok = recognize({S({"A"}), S({"B"})}, pos, &neg);
  EXPECT_EQ(ok.occurrences.size(), 1u);
  EXPECT_TRUE(ok.violations.empty());
}

TEST_F(RecognizerTest, StreamingEventsAndHeuristic) {
  const Vfsm pos = chain({{"A"}, {"B"}, {"C"}});
  StreamingRecognizer r(&pos, nullptr);
  std::vector<RecognitionEvent> ev;
  EXPECT_EQ(r.heuristic(), 3);
  r.push(S({"A"}), ev);
  EXPECT_EQ(r.heuristic(), 2);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].kind, RecognitionEvent::Kind::kStarted);
  EXPECT_EQ(ev[1].kind, RecognitionEvent::Kind::kProgress);
  EXPECT_EQ(ev[1].stage, 1);
  EXPECT_EQ(ev[1].stages, 3);
  EXPECT_EQ(ev[1].distance, 2);
  ev.clear();
  r.push(S({"A"}), ev);  // nothing changes: no event
  EXPECT_TRUE(ev.empty());
  r.push(S({"B"}), ev);
  EXPECT_EQ(r.heuristic(), 1);
  ev.clear();
  r.push(S({"C"}), ev);
  ASSERT_FALSE(ev.empty());
  EXPECT_EQ(ev.back().kind, RecognitionEvent::Kind::kAccepted);
  EXPECT_EQ(ev.back().start, 0);
  EXPECT_EQ(ev.back().step, 3);
  EXPECT_EQ(r.steps(), 4);
}

TEST_F(RecognizerTest, HeuristicIsInfiniteAtViolationAndWithoutAPath) {
  const Vfsm pos = chain({{"A"}, {"B"}});
  const Vfsm neg = chain({{"C"}});
  StreamingRecognizer r(&pos, &neg);
  std::vector<RecognitionEvent> ev;
  r.push(S({"C"}), ev);
  EXPECT_TRUE(r.violated_now());
  EXPECT_EQ(r.heuristic(), Vfsm::kUnreachable);
  const Vfsm empty;
  StreamingRecognizer e(&empty, nullptr);
  EXPECT_EQ(e.heuristic(), Vfsm::kUnreachable);
}

TEST_F(RecognizerTest, StreamingInChunksAgreesWithOffline) {
  const Vfsm pos = Vfsm::from_paths({{S({"A"}), S({"B"})}, {S({"C"}), S({"A"}), S({"D"})}});
  const Vfsm neg = chain({{"D"}, {"D", "B"}});
  // A deterministic pseudo-random trace over {A,B,C,D}.
  Pmts trace;
  std::uint32_t x = 12345;
  const char* names[] = {"A", "B", "C", "D"};
  for (int t = 0; t < 400; ++t) {
    x = x * 1103515245u + 12345u;
    std::vector<PropId> props;
    for (int k = 0; k < 4; ++k) {
      if ((x >> (8 + k)) & 1u) props.push_back(symbols.intern(names[k]));
    }
    trace.emplace_back(props);
  }
  const Recognition offline = recognize(trace, pos, &neg);
  EXPECT_FALSE(offline.occurrences.empty());
  EXPECT_FALSE(offline.violations.empty());
  StreamingRecognizer s(&pos, &neg);
  std::vector<Occurrence> acc, vio;
  for (std::size_t t = 0; t < trace.size();) {
    std::vector<RecognitionEvent> ev;
    for (std::size_t k = 0; k < 7 && t < trace.size(); ++k, ++t) s.push(trace[t], ev);
    for (const auto& e : ev) {
      if (e.kind == RecognitionEvent::Kind::kAccepted) acc.push_back({e.start, e.step});
      if (e.kind == RecognitionEvent::Kind::kViolated) vio.push_back({e.start, e.step});
    }
  }
  EXPECT_EQ(acc, offline.occurrences);
  EXPECT_EQ(vio, offline.violations);
  // Occurrences do not overlap and start no later than they end.
  for (std::size_t k = 0; k < acc.size(); ++k) {
    EXPECT_LE(acc[k].start, acc[k].end);
    if (k) {
      EXPECT_GT(acc[k].start, acc[k - 1].end);
    }
  }
}

TEST_F(RecognizerTest, OneCompiledProgramServesEveryRecognizerOfItsMachines) {
  // The daemon compiles a verb's machines once and hands the program to the
  // recognizer of each binding: sharing it must change no answer, offline or
  // streaming, and recognizers sharing it keep their own runs.
  const Vfsm pos = Vfsm::from_paths({{S({"A"}), S({"B"})}, {S({"C"}), S({"A"}), S({"D"})}});
  const Vfsm neg = chain({{"D"}, {"D", "B"}});
  const auto program = StreamingRecognizer::compile(&pos, &neg);
  const Pmts one = {S({"A"}), S({"B"}), S({"D"}), S({"D", "B"}), S({"C"}), S({"A"}), S({"D"})};
  const Pmts other = {S({"C"}), S({"C", "A"}), S({"A"}), S({"A", "D"}), S({}), S({"A"}), S({"B"})};
  for (const Pmts* trace : {&one, &other}) {
    const Recognition own = recognize(*trace, pos, &neg);
    const Recognition shared = recognize(*trace, pos, &neg, program);
    EXPECT_EQ(shared.occurrences, own.occurrences);
    EXPECT_EQ(shared.violations, own.violations);
    EXPECT_FALSE(own.occurrences.empty());
  }
  StreamingRecognizer a(program, &pos, &neg), b(program, &pos, &neg);
  StreamingRecognizer a_own(&pos, &neg), b_own(&pos, &neg);
  std::vector<RecognitionEvent> ea, eb, ea_own, eb_own;
  for (std::size_t t = 0; t < one.size(); ++t) {
    a.push(one[t], ea);
    b.push(other[t], eb);
    a_own.push(one[t], ea_own);
    b_own.push(other[t], eb_own);
    EXPECT_EQ(a.heuristic(), a_own.heuristic());
  }
  EXPECT_EQ(ea, ea_own);
  EXPECT_EQ(eb, eb_own);
  EXPECT_NE(ea, eb);
  // A null program: the recognizer compiles its own.
  StreamingRecognizer c(nullptr, &pos, &neg);
  std::vector<RecognitionEvent> ec;
  for (const State& s : one) c.push(s, ec);
  EXPECT_EQ(ec, ea_own);
}

TEST_F(RecognizerTest, AVerbAlreadyUnderWayStartsAtTheStageItsFirstStateHolds) {
  const Vfsm pos = chain({{"A"}, {"B"}, {"C"}});
  auto accepts = [&](bool under_way, const std::vector<State>& trace) {
    StreamingRecognizer r(&pos, nullptr);
    std::vector<RecognitionEvent> events;
    bool accepted = false;
    for (std::size_t k = 0; k < trace.size(); ++k) {
      events.clear();
      if (k == 0 && under_way) {
        r.push_under_way(trace[k], events);
      } else {
        r.push(trace[k], events);
      }
      accepted = accepted || r.accepted_now();
    }
    return accepted;
  };
  // B at the start: the stage after B is active, so C completes the verb;
  // fed plainly, the start node would need A first.
  EXPECT_TRUE(accepts(true, {S({"B"}), S({"C"})}));
  EXPECT_FALSE(accepts(false, {S({"B"}), S({"C"})}));
  // Only the first state counts: B later is no shortcut.
  EXPECT_FALSE(accepts(true, {S({}), S({"B"}), S({"C"})}));
  // The terminal is never made active: C at the start accepts nothing.
  {
    StreamingRecognizer r(&pos, nullptr);
    std::vector<RecognitionEvent> events;
    r.push_under_way(S({"C"}), events);
    EXPECT_FALSE(r.accepted_now());
  }
  // A wait (an empty stage) holds in every state: it is not "under way".
  const Vfsm waiting = chain({{"A"}, {}, {"C"}});
  StreamingRecognizer w(&waiting, nullptr);
  std::vector<RecognitionEvent> events;
  w.push_under_way(S({"X"}), events);
  EXPECT_EQ(w.positive_nodes(), (std::vector<NodeId>{Vfsm::kStart}));
}

}  // namespace
}  // namespace verbd
