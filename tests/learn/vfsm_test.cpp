// Verb FSM learners: containment, most-general paths, machine shape, the
// signature-pruned learner's fraction semantics and fallback, JSON.
#include "core/learn/vfsm.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <nlohmann/json.hpp>

#include "support/states.h"

namespace verbd {
namespace {

class VfsmTest : public ::testing::Test {
 protected:
  State S(std::initializer_list<const char*> names) { return testing::state_of(symbols, names); }
  SymbolTable symbols;
};

TEST_F(VfsmTest, PathContainsNeedsAShorterPathAndAStatewiseSupersetWindow) {
  const Pmts a = {S({"A", "B"}), S({"C"}), S({"D"})};
  EXPECT_TRUE(path_contains(a, {S({"A"}), S({"C"})}));   // window 0..1
  EXPECT_TRUE(path_contains(a, {S({"C"}), S({"D"})}));   // window 1..2
  EXPECT_FALSE(path_contains(a, {S({"C"}), S({"A"})}));  // order matters
  EXPECT_FALSE(path_contains(a, {S({"A"}), S({"D"})}));  // must be contiguous
  EXPECT_FALSE(path_contains(a, a));                     // not shorter
}

TEST_F(VfsmTest, MostGeneralPathsKeepTheWeakest) {
  std::vector<Pmts> stored;
  add_most_general(stored, {S({"A"}), S({"B"})});
  // More specific (contains the stored path in a window): not added.
  add_most_general(stored, {S({"X"}), S({"A", "Q"}), S({"B"})});
  ASSERT_EQ(stored.size(), 1u);
  // Unrelated: added.
  add_most_general(stored, {S({"C"}), S({"D"})});
  EXPECT_EQ(stored.size(), 2u);
  // More general than the first: replaces it.
  add_most_general(stored, {S({"A"})});
  ASSERT_EQ(stored.size(), 2u);
  EXPECT_EQ(stored[1], (Pmts{S({"A"})}));
  // A duplicate and an empty path change nothing.
  add_most_general(stored, {S({"A"})});
  add_most_general(stored, {});
  EXPECT_EQ(stored.size(), 2u);
}

TEST_F(VfsmTest, ChainsMergeIntoAPrefixTreeWithOneTerminal) {
  // [A,B] and [A,C]: start -A-> n1, n1 -B-> T, n1 -C-> T.
  const Vfsm m = Vfsm::from_paths({{S({"A"}), S({"B"})}, {S({"A"}), S({"C"})}});
  EXPECT_EQ(m.node_count(), 3u);
  EXPECT_EQ(m.edge_count(), 3u);
  ASSERT_EQ(m.out_edges(Vfsm::kStart).size(), 1u);
  const NodeId n1 = m.out_edges(Vfsm::kStart)[0].to;
  EXPECT_FALSE(m.is_terminal(n1));
  ASSERT_EQ(m.out_edges(n1).size(), 2u);
  EXPECT_EQ(m.out_edges(n1)[0].to, m.out_edges(n1)[1].to);
  EXPECT_TRUE(m.is_terminal(m.out_edges(n1)[0].to));
  EXPECT_EQ(m.distance_to_accept(Vfsm::kStart), 2);
  EXPECT_EQ(m.distance_to_accept(n1), 1);
  EXPECT_EQ(m.depth(), 2);
  // The terminal's self-loop holds on either of its in-labels.
  EXPECT_EQ(m.in_labels(m.out_edges(n1)[0].to).size(), 2u);
}

TEST_F(VfsmTest, RepeatedStatesInAPathMakeNoCycle) {
  // A, B, A, B: the prefix tree is a chain of four edges, searches end.
  const Vfsm m = learn_core_vfsm({{S({"A"}), S({"B"}), S({"A"}), S({"A"}), S({"B"})}});
  EXPECT_EQ(m.node_count(), 5u);  // start + 3 inner + terminal
  EXPECT_EQ(m.depth(), 4);
  EXPECT_EQ(m.distance_to_accept(Vfsm::kStart), 4);
}

TEST_F(VfsmTest, CoreLearnerTrimsEmptyEndsKeepsWaitsAndDropsSpecificPaths) {
  // The leading empty state goes, the inner one stays as a wait: [A, {}, B].
  // The second path contains it (window 1..3, {} holds anywhere): dropped.
  const Vfsm m = learn_core_vfsm({{S({}), S({"A"}), S({}), S({"B"}), S({})},
                                  {S({"A", "X"}), S({"A"}), S({"Q"}), S({"B", "Y"})}});
  EXPECT_EQ(m.node_count(), 4u);  // start, A, wait, terminal
  EXPECT_EQ(m.edge_count(), 3u);
  const NodeId a = m.out_edges(Vfsm::kStart)[0].to;
  ASSERT_EQ(m.out_edges(a).size(), 1u);
  EXPECT_TRUE(m.out_edges(a)[0].label.empty());
}

TEST_F(VfsmTest, NoPathGivesTheEmptyMachine) {
  const Vfsm m = learn_core_vfsm({});
  EXPECT_TRUE(m.empty());
  EXPECT_EQ(m.node_count(), 1u);
  EXPECT_EQ(m.distance_to_accept(Vfsm::kStart), Vfsm::kUnreachable);
}

// The paper's learner: signature weights, no consistency step, open labels.
SignatureVfsmOptions paper_options() {
  SignatureVfsmOptions o;
  o.support = TokenSupport::kSignatureWeight;
  o.consistent = false;
  o.closed = false;
  return o;
}

TEST_F(VfsmTest, SignatureLearnerKeepsFluentsOfTokensSeenInTheFraction) {
  // Five traces: A[0,2) meets B[2,4) in all, plus a noise fluent N_i[0,4)
  // unique to each. Tokens (A meets B) has weight 5 >= 0.8·5; the tokens
  // with N_i have weight 1: pruned, so every trace becomes [ {A}, {B} ].
  std::vector<FluentTrace> traces;
  for (int i = 0; i < 5; ++i) {
    const PropId noise = symbols.intern("N" + std::to_string(i) + "(x)");
    traces.push_back({{{symbols.intern("A(x)"), 0, 2}, {symbols.intern("B(x)"), 2, 4}, {noise, 0, 4}},
                      4});
  }
  const SignatureVfsm r = learn_signature_vfsm(traces, symbols, paper_options());
  EXPECT_DOUBLE_EQ(r.fraction_used, 0.8);
  EXPECT_TRUE(r.note.empty());
  ASSERT_EQ(r.paths.size(), 1u);
  EXPECT_EQ(r.paths[0], (Pmts{S({"A(x)"}), S({"B(x)"})}));
  EXPECT_EQ(r.machine.node_count(), 3u);
  // The default learner agrees. Its stages are closed over the contacts
  // only, and A and B are none: the labels stay open.
  SignatureVfsmOptions closed;
  closed.closed = true;
  const SignatureVfsm d = learn_signature_vfsm(traces, symbols, closed);
  ASSERT_EQ(d.paths.size(), 1u);
  EXPECT_EQ(d.paths[0], (Pmts{S({"A(x)"}), S({"B(x)"})}));
}

TEST_F(VfsmTest, SignatureLearnerFractionIsATrueFraction) {
  // Four of five traces have (A meets B); the fifth has A alone with C.
  // 4 >= 0.8·5, so (A meets B) survives.
  std::vector<FluentTrace> traces;
  for (int i = 0; i < 4; ++i) {
    traces.push_back({{{symbols.intern("A(x)"), 0, 2}, {symbols.intern("B(x)"), 2, 4}}, 4});
  }
  traces.push_back({{{symbols.intern("A(x)"), 0, 2}, {symbols.intern("C(x)"), 2, 4}}, 4});
  const SignatureVfsm r = learn_signature_vfsm(traces, symbols, paper_options());
  EXPECT_DOUBLE_EQ(r.fraction_used, 0.8);
  // The fifth trace keeps no fluent (its only token has weight 1).
  ASSERT_EQ(r.paths.size(), 1u);
  EXPECT_EQ(r.paths[0], (Pmts{S({"A(x)"}), S({"B(x)"})}));
  // Counting propositions too, the fifth keeps A (in 5 of 5) and is the
  // most general path: A alone was a success there.
  SignatureVfsmOptions o;
  o.closed = false;
  const SignatureVfsm d = learn_signature_vfsm(traces, symbols, o);
  ASSERT_EQ(d.paths.size(), 1u);
  EXPECT_EQ(d.paths[0], (Pmts{S({"A(x)"})}));
}

TEST_F(VfsmTest, TwinTokensOfASymmetricRelationCountForNothing) {
  // Each trace has Near(a,b) = Near(b,a) somewhere, the only token they
  // share; every other token is its own. The twins' "equals" token is in all
  // five traces, but says nothing about time: with it ignored, no token
  // survives at 0.8 — Near survives as a proposition (5 of 5), alone.
  std::vector<FluentTrace> traces;
  const PropId ab = symbols.intern("Near(a,b)"), ba = symbols.intern("Near(b,a)");
  for (int i = 0; i < 5; ++i) {
    const PropId own = symbols.intern("Own" + std::to_string(i) + "(a)");
    traces.push_back({{{ab, i, i + 2}, {ba, i, i + 2}, {own, i + 1, i + 4}}, 8});
  }
  SignatureVfsmOptions o;
  o.closed = false;
  const SignatureVfsm r = learn_signature_vfsm(traces, symbols, o);
  ASSERT_EQ(r.paths.size(), 1u);
  EXPECT_EQ(r.paths[0], (Pmts{State({ab, ba})}));
}

TEST_F(VfsmTest, PropositionsSurviveWhenTheirTokensSplitBetweenOrders) {
  // meet: A and B both arrive and stay, in either order. (A finishes-with
  // B) and (B finishes-with A) are each in half the traces: neither token
  // survives at 0.8, but A and B (in every trace) do, and the generalized
  // traces have both orders.
  const PropId a = symbols.intern("Collision(agent,place)"), b = symbols.intern("Collision(other,place)");
  std::vector<FluentTrace> traces;
  for (int i = 0; i < 4; ++i) {
    const bool a_first = i % 2 == 0;
    traces.push_back({{{a, a_first ? 2 : 4, 8}, {b, a_first ? 4 : 2, 8}}, 8});
  }
  SignatureVfsmOptions o;
  o.closed = false;
  o.consistent = false;
  const SignatureVfsm r = learn_signature_vfsm(traces, symbols, o);
  ASSERT_EQ(r.paths.size(), 2u);
  EXPECT_EQ(r.paths[0], (Pmts{State({a}), State({a, b})}));
  EXPECT_EQ(r.paths[1], (Pmts{State({b}), State({a, b})}));
  // Both arrivals are contacts every trace ends with, the verb's outcome:
  // the consistency step keeps both orders rather than drop an arrival to
  // make the paths agree (the machine would then accept "the other reached
  // the place" alone).
  o.consistent = true;
  const SignatureVfsm c = learn_signature_vfsm(traces, symbols, o);
  ASSERT_EQ(c.paths.size(), 2u);
  EXPECT_EQ(c.paths[0], (Pmts{State({a}), State({a, b})}));
  EXPECT_EQ(c.paths[1], (Pmts{State({b}), State({a, b})}));
  // With signature weights, the paper's learner keeps nothing at 0.8 and
  // falls back.
  EXPECT_LT(learn_signature_vfsm(traces, symbols, paper_options()).fraction_used, 0.8);
}

TEST_F(VfsmTest, ConsistencyDropsFlickeringPropositionsUntilTheTracesAgree) {
  // Every trace: Here(a)[0,3) then There(a)[3,8) — shared — and Moving(a)
  // flickering at different steps in each (two or three fluents). With
  // Moving the five generalized traces are five paths; without it they are
  // one: [Here, There].
  const PropId here = symbols.intern("Here(a)"), there = symbols.intern("There(a)"),
               moving = symbols.intern("Moving(a)");
  std::vector<FluentTrace> traces;
  for (int i = 0; i < 5; ++i) {
    std::vector<Fluent> f = {{here, 0, 3}, {there, 3, 8}, {moving, 0, 1 + i % 3}, {moving, 4 + i % 2, 6}};
    if (i % 2 == 0) f.push_back({moving, 7, 8});
    traces.push_back({f, 8});
  }
  SignatureVfsmOptions o;
  o.closed = false;
  o.consistent = false;
  EXPECT_GT(learn_signature_vfsm(traces, symbols, o).paths.size(), 1u);
  o.consistent = true;
  const SignatureVfsm r = learn_signature_vfsm(traces, symbols, o);
  ASSERT_EQ(r.paths.size(), 1u);
  EXPECT_EQ(r.paths[0], (Pmts{State({here}), State({there})}));
}

TEST_F(VfsmTest, ConsistencyTellsABumpFromAFlicker) {
  // Every trace: Near(a)[0,10); Moving(a) twice, at steps of its own (a
  // flicker: two fluents three steps apart); Touch(a) from step 4 to the
  // end, interrupted twice for one step (bumps). Counted as they come, Touch
  // has three fluents and would go before Moving's two; with one-step gaps
  // bridged it has one, so the flicker goes and the traces agree on a path
  // that ends touching.
  const PropId near = symbols.intern("Near(a)"), touch = symbols.intern("Touch(a)"),
               moving = symbols.intern("Moving(a)");
  std::vector<FluentTrace> traces;
  for (int i = 0; i < 4; ++i) {
    const int b1 = 5 + i % 2, b2 = 8;
    traces.push_back({{{near, 0, 10}, {moving, 0, 1 + i % 2}, {moving, 4 + i % 2, 5 + i % 2},
                       {touch, 4, b1}, {touch, b1 + 1, b2}, {touch, b2 + 1, 10}},
                      10});
  }
  SignatureVfsmOptions o;
  o.closed = false;
  const SignatureVfsm r = learn_signature_vfsm(traces, symbols, o);
  ASSERT_EQ(r.paths.size(), 1u);
  ASSERT_FALSE(r.paths[0].empty());
  EXPECT_TRUE(r.paths[0].back().contains(touch));
  for (const State& s : r.paths[0]) EXPECT_FALSE(s.contains(moving));
}

TEST_F(VfsmTest, ConsistencyNeverLeavesATraceWithoutAPath) {
  // Two traces share nothing: each path needs its own propositions, so the
  // step keeps two paths rather than drop a trace.
  const PropId a = symbols.intern("A(x)"), b = symbols.intern("B(x)");
  std::vector<FluentTrace> traces = {{{{a, 0, 4}}, 4}, {{{b, 0, 4}}, 4}};
  SignatureVfsmOptions o;
  o.fraction = 0.5;
  o.closed = false;
  const SignatureVfsm r = learn_signature_vfsm(traces, symbols, o);
  EXPECT_EQ(r.paths.size(), 2u);
}

TEST_F(VfsmTest, ClosedStagesRejectALaterStageStartingEarly) {
  // follow: the leader arrives (L), then the agent (L and A). With closed
  // stages, a trace where the agent arrives first (A, then L and A) does not
  // start the first stage when both are there: the first label is {L, !A}.
  const PropId l = symbols.intern("Collision(leader,place)"), a = symbols.intern("Collision(agent,place)");
  std::vector<FluentTrace> traces;
  for (int i = 0; i < 3; ++i) traces.push_back({{{l, 2 + i, 10}, {a, 6 + i, 10}}, 10});
  SignatureVfsmOptions o;
  o.closed = true;
  const SignatureVfsm r = learn_signature_vfsm(traces, symbols, o);
  ASSERT_EQ(r.paths.size(), 1u);
  EXPECT_EQ(r.paths[0], (Pmts{State({l, negated(a)}), State({l, a})}));
  EXPECT_TRUE(State({l}).satisfies(r.paths[0][0]));
  EXPECT_FALSE(State({l, a}).satisfies(r.paths[0][0]));
  // JSON and DOT name negated literals with a "!".
  const auto j = r.machine.to_json(symbols);
  EXPECT_NE(j.dump().find("\"!Collision(agent,place)\""), std::string::npos);
  SymbolTable fresh;
  auto back = Vfsm::from_json(j, fresh);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->to_json(fresh), j);
}

TEST_F(VfsmTest, TracesEndWhereTheirOutcomeFirstHolds) {
  // go: approach (Near), touch the place, then bounce at it (Touch broken
  // and restored, Near flickering) in a different rhythm in each trace. The
  // verb is done at the first touch; the dwell after it is not part of it,
  // so every trace gives the same path and nothing of the bouncing: not the
  // touch broken and restored (a wait between two touches). Near, a spatial
  // relation, goes: the machine is the outcome alone.
  const PropId near = symbols.intern("Near(agent,place)"), touch = symbols.intern("Collision(agent,place)");
  std::vector<FluentTrace> traces;
  for (int i = 0; i < 4; ++i) {
    traces.push_back({{{near, 1, 5}, {near, 7 + i, 8 + i}, {touch, 4, 6}, {touch, 8 + i, 12}}, 12});
  }
  const SignatureVfsm r = learn_signature_vfsm(traces, symbols);
  ASSERT_EQ(r.paths.size(), 1u);
  EXPECT_EQ(r.paths[0], (Pmts{State({touch})}));
}

TEST_F(VfsmTest, ATraceThatGoesOnAfterTheVerbDoesNotEraseTheOutcome) {
  // Four demonstrations end touching the place; a fifth (a robot success
  // stored whole) touches it and moves on. 4 of 5 is the fraction: the touch
  // is still the outcome, the four are cut there, the fifth stays whole, and
  // the machine still ends at the touch.
  const PropId near = symbols.intern("Near(agent,place)"), touch = symbols.intern("Collision(agent,place)");
  std::vector<FluentTrace> traces;
  for (int i = 0; i < 4; ++i) traces.push_back({{{near, 1, 5}, {touch, 4, 9}}, 9});
  traces.push_back({{{near, 1, 5}, {touch, 4, 6}}, 9});
  const SignatureVfsm r = learn_signature_vfsm(traces, symbols);
  ASSERT_FALSE(r.paths.empty());
  for (const Pmts& p : r.paths) EXPECT_TRUE(std::any_of(p.begin(), p.end(), [&](const State& s) { return s.contains(touch); }));
  EXPECT_EQ(r.paths.front(), (Pmts{State({touch})}));
}

TEST_F(VfsmTest, OneTraceTellsNothingButItsContacts) {
  // A single demonstration: its spatial relations (Facing, Moving) are
  // incidental, its contacts are the events. The machine is "touch the
  // waypoint, then (after anything) the place" — and the place whatever
  // else touches then (the outcome stage stays open).
  const PropId facing = symbols.intern("InFrontOf(agent,place)"), moving = symbols.intern("Moving(agent)"),
               waypoint = symbols.intern("Collision(agent,waypoint)"), place = symbols.intern("Collision(agent,place)");
  const std::vector<FluentTrace> one = {
      {{{facing, 0, 9}, {moving, 1, 3}, {moving, 4, 8}, {waypoint, 3, 4}, {place, 8, 9}}, 9}};
  const SignatureVfsm r = learn_signature_vfsm(one, symbols);
  ASSERT_EQ(r.paths.size(), 1u);
  EXPECT_EQ(r.paths[0], (Pmts{State({waypoint, negated(place)}), State(), State({place})}));
}

TEST_F(VfsmTest, OneTraceEndingInNoContactKeepsItsRelations) {
  // A go violation, cut where the agent left the place: its contacts alone
  // would make "touch the place" the violation. It ends in no contact, so
  // it keeps what it has: the agent moving away after touching.
  const PropId away = symbols.intern("DistanceIncreased(agent,place)"),
               place = symbols.intern("Collision(agent,place)");
  const std::vector<FluentTrace> one = {{{{place, 2, 5}, {away, 4, 6}}, 6}};
  const SignatureVfsm r = learn_signature_vfsm(one, symbols);
  ASSERT_EQ(r.paths.size(), 1u);
  EXPECT_EQ(r.paths[0], (Pmts{State({place}), State({place, away}), State({away, negated(place)})}));
}

TEST_F(VfsmTest, TracesThatAgreeOnASpatialRelationStillKeepOnlyTheirContacts) {
  // Three go demonstrations that all approach facing the place: their paths
  // agree with InFrontOf in them, yet it is incidental (a fourth may come
  // from behind). The machine is the touch alone, which an approach
  // backwards also reaches.
  const PropId facing = symbols.intern("InFrontOf(agent,place)"),
               closer = symbols.intern("DistanceDecreased(agent,place)"),
               behind = symbols.intern("Behind(agent,place)"), place = symbols.intern("Collision(agent,place)");
  std::vector<FluentTrace> traces;
  for (int i = 0; i < 3; ++i) traces.push_back({{{facing, 0, 4 + i}, {closer, 1, 5 + i}, {place, 4 + i, 6 + i}}, 6 + i});
  const SignatureVfsm r = learn_signature_vfsm(traces, symbols);
  ASSERT_EQ(r.paths.size(), 1u);
  EXPECT_EQ(r.paths[0], (Pmts{State({place})}));
  EXPECT_TRUE(State({behind, closer, place}).satisfies(r.paths[0].back()));
  // Without the consistency step (the paper's), the relations stay.
  SignatureVfsmOptions o;
  o.consistent = false;
  const SignatureVfsm kept = learn_signature_vfsm(traces, symbols, o);
  ASSERT_FALSE(kept.paths.empty());
  EXPECT_TRUE(kept.paths[0].front().contains(facing));
}

TEST_F(VfsmTest, APathEndsInTheOutcomeAloneAndANegativeMachineStaysSpecific) {
  // go_via: touch the waypoint, then the place while moving away from the
  // waypoint. The last stage is the outcome (the touch) alone, and open: a
  // place that overlaps the waypoint is reached while still on it.
  const PropId away = symbols.intern("DistanceIncreased(agent,waypoint)"),
               waypoint = symbols.intern("Collision(agent,waypoint)"), place = symbols.intern("Collision(agent,place)");
  std::vector<FluentTrace> traces;
  for (int i = 0; i < 3; ++i) traces.push_back({{{waypoint, 1, 3}, {away, 3, 9}, {place, 7, 9}}, 9});
  const SignatureVfsm r = learn_signature_vfsm(traces, symbols);
  ASSERT_EQ(r.paths.size(), 1u);
  EXPECT_EQ(r.paths[0], (Pmts{State({waypoint, negated(place)}), State(), State({place})}));
  EXPECT_TRUE(State({waypoint, place}).satisfies(r.paths[0].back()));
  EXPECT_FALSE(State({waypoint, place}).satisfies(r.paths[0].front()));
  // As a negative machine (one violation: the place touched first), it keeps
  // what the mistake had: not "touch the place" alone.
  SignatureVfsmOptions negative;
  negative.generalize = false;
  const std::vector<FluentTrace> one = {{{{away, 0, 5}, {place, 4, 5}}, 5}};
  const SignatureVfsm n = learn_signature_vfsm(one, symbols, negative);
  ASSERT_EQ(n.paths.size(), 1u);
  EXPECT_EQ(n.paths[0], (Pmts{State({away, negated(place)}), State({away, place})}));
}

TEST_F(VfsmTest, SignatureLearnerFallsBackRatherThanBuildAnEmptyMachine) {
  // No token is shared: 0.8, 0.4 leave nothing; the last try keeps all.
  std::vector<FluentTrace> traces;
  for (int i = 0; i < 5; ++i) {
    const std::string k = std::to_string(i);
    traces.push_back({{{symbols.intern("X" + k + "(x)"), 0, 2}, {symbols.intern("Y" + k + "(x)"), 2, 4}},
                      4});
  }
  const SignatureVfsm r = learn_signature_vfsm(traces, symbols);
  EXPECT_FALSE(r.machine.empty());
  EXPECT_LT(r.fraction_used, 0.8);
  EXPECT_NE(r.note.find("left no fluent"), std::string::npos);
  EXPECT_EQ(r.paths.size(), 5u);
}

TEST_F(VfsmTest, JsonRoundTripAndCycleRejection) {
  const Vfsm m = Vfsm::from_paths({{S({"A(x)", "B(x)"}), S({"C(x)"})}, {S({"D(x)"})}});
  SymbolTable other;
  auto back = Vfsm::from_json(m.to_json(symbols), other);
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(back->to_json(other), m.to_json(symbols));
  nlohmann::json cyclic = {{"format", "verbd.vfsm/1"},
                           {"nodes", 3},
                           {"terminal", {2}},
                           {"edges",
                            {{{"from", 0}, {"to", 1}, {"label", {"A"}}},
                             {{"from", 1}, {"to", 0}, {"label", {"B"}}},
                             {{"from", 1}, {"to", 2}, {"label", {"C"}}}}}};
  auto bad = Vfsm::from_json(cyclic, other);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("cycle"), std::string::npos);
  nlohmann::json out_of_range = cyclic;
  out_of_range["edges"] = {{{"from", 0}, {"to", 7}, {"label", {"A"}}}};
  EXPECT_FALSE(Vfsm::from_json(out_of_range, other).ok());
  EXPECT_FALSE(Vfsm::from_json(nlohmann::json::array(), other).ok());
}

TEST_F(VfsmTest, StageStatsCreditEachStepToTheStageNearestAcceptance) {
  // A → B: the start until A holds, node 1 while A holds, done at B.
  const Vfsm m = Vfsm::from_paths({{S({"A"}), S({"B"})}});
  const Pmts trace = {S({"D"}), S({"D", "E"}), S({"A", "D"}), S({"A"}), S({"B"}), S({"B", "D"})};
  const Vfsm with = m.with_stage_stats({trace, {S({"E"})}});
  ASSERT_TRUE(with.has_stage_stats());
  EXPECT_FALSE(m.has_stage_stats());
  const auto& start = with.stage_stats(Vfsm::kStart);
  EXPECT_EQ(start.steps, 3);  // D, D E, and E of the second trace
  EXPECT_DOUBLE_EQ(start.of(symbols.intern("D")), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(start.of(symbols.intern("E")), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(start.of(symbols.intern("A")), 0.0);
  const auto& one = with.stage_stats(1);
  EXPECT_EQ(one.steps, 2);  // A D, A; the steps from acceptance on count nowhere
  EXPECT_DOUBLE_EQ(one.of(symbols.intern("A")), 1.0);
  EXPECT_DOUBLE_EQ(one.of(symbols.intern("D")), 0.5);
  EXPECT_EQ(with.stage_stats(2).steps, 0);
  // Recognition reads nothing of it: the machine is the same otherwise.
  EXPECT_EQ(with.node_count(), m.node_count());
  EXPECT_EQ(with.edge_count(), m.edge_count());
}

TEST_F(VfsmTest, StageStatsSurviveJsonAndBadOnesAreRejected) {
  const Vfsm m = Vfsm::from_paths({{S({"A"}), S({"B"})}})
                     .with_stage_stats({{S({"D"}), S({"A", "D"}), S({"B"})}});
  const nlohmann::json j = m.to_json(symbols);
  ASSERT_TRUE(j.contains("stages"));
  EXPECT_EQ(j["stages"][0]["node"], 0);
  EXPECT_EQ(j["stages"][0]["steps"], 1);
  EXPECT_DOUBLE_EQ(j["stages"][0]["share"]["D"].get<double>(), 1.0);
  SymbolTable other;
  auto back = Vfsm::from_json(j, other);
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(back->to_json(other), j);
  EXPECT_DOUBLE_EQ(back->stage_stats(1).of(other.intern("A")), 1.0);
  // A machine without stats writes none (the format stays as it was).
  EXPECT_FALSE(Vfsm::from_paths({{S({"A"})}}).to_json(symbols).contains("stages"));
  nlohmann::json bad = j;
  bad["stages"][0]["node"] = 9;
  EXPECT_EQ(Vfsm::from_json(bad, other).error().where, "stages[0]");
  bad = j;
  bad["stages"][0]["share"]["D"] = 1.5;
  EXPECT_EQ(Vfsm::from_json(bad, other).error().where, "stages[0].share.D");
  bad = j;
  bad["stages"][0]["steps"] = -1;
  EXPECT_FALSE(Vfsm::from_json(bad, other).ok());
}

TEST_F(VfsmTest, ContactOrdersAreWhatEveryTraceDidFirst) {
  const Vfsm m = Vfsm::from_paths({{S({"Collision(a,p)"})}});
  const Pmts one = {S({"Near(a,w)"}), S({"Collision(a,w)"}), S({}), S({"Collision(a,p)", "Collision(a,q)"})};
  const Pmts two = {S({"Collision(a,w)"}), S({"Collision(a,q)"}), S({"Collision(a,p)"})};
  const Vfsm with = m.with_contact_orders({one, two}, symbols);
  const PropId w = symbols.intern("Collision(a,w)"), p = symbols.intern("Collision(a,p)"),
               q = symbols.intern("Collision(a,q)");
  // w before p and before q in both; q and p together in one, q first in the
  // other: no order between them. Near is no contact.
  std::vector<std::pair<PropId, PropId>> expected = {{w, p}, {w, q}};
  auto got = with.contact_orders();
  std::sort(got.begin(), got.end());
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(got, expected);
  // One trace orders nothing; a contact missing from a trace orders nothing.
  EXPECT_TRUE(m.with_contact_orders({one}, symbols).contact_orders().empty());
  const Pmts no_w = {S({"Collision(a,q)"}), S({"Collision(a,p)"})};
  got = m.with_contact_orders({one, two, no_w}, symbols).contact_orders();
  EXPECT_TRUE(got.empty() || std::none_of(got.begin(), got.end(), [&](const auto& o) { return o.first == w; }));
  // JSON keeps them; a malformed entry is an error naming "before".
  SymbolTable other;
  nlohmann::json j = with.to_json(symbols);
  ASSERT_TRUE(j.contains("before"));
  auto back = Vfsm::from_json(j, other);
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(back->contact_orders().size(), 2u);
  j["before"] = {{"Collision(a,w)"}};
  EXPECT_EQ(Vfsm::from_json(j, other).error().where, "before");
}

}  // namespace
}  // namespace verbd
