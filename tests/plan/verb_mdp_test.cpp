// The combined world × VFSM MDP and execution with UCT, on generated go
// scenarios (no data needed).
#include "core/plan/verb_mdp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/recognize/recognizer.h"
#include "core/sim/generator.h"
#include "core/sim/horizon.h"
#include "core/teach/demonstrations.h"
#include "core/teach/recognize_eval.h"
#include "support/open_field.h"
#include "support/go_demonstrations.h"
#include "support/states.h"

namespace verbd {
namespace {

// A go model learned from the teacher's demonstrations of 8 generated go
// scenarios (seed 5).
struct GoModel {
  SymbolTable symbols;
  Vfsm positive;
  GoModel() {
    positive = learn_vfsm(VfsmKind::kSignature, testing::lifted_go_demonstrations(symbols), symbols);
  }
};

using verbd::testing::open_field;  // the place 2 m ahead

// The go model on a field: its scene, extractor and binding.
struct GoField {
  GoModel m;
  sim::Scene scene;
  sim::RelationExtractor extractor;
  RoleBinding binding = {{"agent", "person"}, {"place", "place"}};
  explicit GoField(const sim::Scenario& sc = open_field())
      : scene(sim::make_scene(sc).value()), extractor(scene.objects, m.symbols) {}
};

// The index of an action ("1000" = forward) in sim::all_actions().
int action_index(const char* bits) {
  int k = 0;
  while (sim::all_actions()[static_cast<std::size_t>(k)].str() != bits) ++k;
  return k;
}

TEST(VerbMdp, TransitionsAreDeterministicAndLiftedForTheRecognizer) {
  GoField f;
  GoModel& m = f.m;
  const VerbMdp mdp(f.scene, f.extractor, f.binding, m.positive, nullptr, m.symbols, 30);
  const auto s0 = mdp.initial();
  const auto a = mdp.step(s0, 8), b = mdp.step(s0, 8);  // the same action twice
  EXPECT_EQ(a.next.world, b.next.world);
  EXPECT_EQ(mdp.key(a.next), mdp.key(b.next));
  EXPECT_NE(mdp.key(a.next), mdp.key(mdp.step(s0, 0).next));
  // The grounded state names objects; the machine's labels name roles.
  bool grounded = false;
  for (PropId p : a.next.grounded.props()) {
    grounded |= m.symbols.name(p).find("person") != std::string::npos;
  }
  EXPECT_TRUE(grounded);
  EXPECT_GE(mdp.potential(s0), 1.0);
}

TEST(Execute, ReachesThePlaceInAnObstacleFreeGoScenario) {
  GoModel m;
  ExecuteOptions o;
  auto ex = execute(open_field(), "go", {{"agent", "person"}, {"place", "place"}}, m.positive, nullptr,
                    m.symbols, o);
  ASSERT_TRUE(ex.ok()) << ex.error().describe();
  EXPECT_EQ(ex->verdict.label, Label::kSuccess);
  EXPECT_TRUE(ex->accepted);
  EXPECT_LE(ex->trajectory.steps.size(), 31u);
  // Determinism for a seed: the same run again gives the same actions.
  auto again = execute(open_field(), "go", {{"agent", "person"}, {"place", "place"}}, m.positive,
                       nullptr, m.symbols, o);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->trajectory.actions(), ex->trajectory.actions());
}

// go between a person and a place with a second agent, "other", in the
// field: the demonstrations never touch it.
TEST(VerbMdp, AContactNoDemonstrationMadeIsAViolation) {
  GoModel m;
  sim::Scenario sc = open_field(4, 0);
  sim::ObjectSpec other{"other", sim::ObjectClass::kAgent, {}, 0.25};
  other.start.x = 10.6;  // just ahead of the person
  other.start.y = 10;
  sc.objects.push_back(other);
  const sim::Scene scene = sim::make_scene(sc).value();
  const sim::RelationExtractor extractor(scene.objects, m.symbols);
  const RoleBinding binding = {{"agent", "person"}, {"place", "place"}, {"other", "other"}};
  ASSERT_TRUE(m.positive.has_stage_stats());
  auto forward_into_other = [&](const VerbMdp& mdp) {
    auto s = mdp.initial();
    for (int k = 0; k < 10; ++k) {
      auto t = mdp.step(s, action_index("1000"));
      if (t.terminal) {
        EXPECT_EQ(t.goal, t.cost == 0.0);  // a violation is no goal: UCT plans only to goals
        return t.cost;
      }
      s = std::move(t.next);
    }
    return -1.0;
  };
  const VerbMdp forbidding(scene, extractor, binding, m.positive, nullptr, m.symbols, 30, 0.5, true);
  EXPECT_DOUBLE_EQ(forward_into_other(forbidding), 30.0);
  {
    auto s = forbidding.initial();
    EXPECT_FALSE(forbidding.forbidden(s));
  }
  const VerbMdp permissive(scene, extractor, binding, m.positive, nullptr, m.symbols, 30, 0.5, false);
  EXPECT_NE(forward_into_other(permissive), 30.0);

  // The same contact held from the first state is the scene: not forbidden.
  sim::Scenario touching = sc;
  touching.objects.back().start.x = 10.45;  // centres 0.45 m apart, radii 0.25
  const sim::Scene scene2 = sim::make_scene(touching).value();
  const sim::RelationExtractor extractor2(scene2.objects, m.symbols);
  const VerbMdp from_start(scene2, extractor2, binding, m.positive, nullptr, m.symbols, 30, 0.5, true);
  const auto s0 = from_start.initial();
  ASSERT_TRUE(s0.lifted.contains(*m.symbols.find("Collision(agent,other)")));
  EXPECT_FALSE(from_start.forbidden(s0));
  EXPECT_NE(forward_into_other(from_start), 30.0);
}

// go_via's order, taught by two demonstrations that touch a waypoint before
// the place: touching the place first is a violation, after it is not.
TEST(VerbMdp, AContactOutOfTheDemonstrationsOrderIsAViolation) {
  SymbolTable symbols;
  auto S = [&](std::initializer_list<const char*> names) { return testing::state_of(symbols, names); };
  const Pmts demo = {S({}), S({"Collision(agent,waypoint)"}), S({}), S({"Collision(agent,place)"})};
  const Vfsm positive = Vfsm::from_paths({{S({"Collision(agent,place)"})}}).with_contact_orders({demo, demo}, symbols);
  ASSERT_EQ(positive.contact_orders().size(), 1u);
  auto field = [](double waypoint_dx) {
    sim::Scenario sc = open_field(1.5, 0);  // the place ahead
    sim::ObjectSpec w{"waypoint", sim::ObjectClass::kObstacle, {}, 0.5};
    w.start.x = 10 + waypoint_dx;
    w.start.y = 10;
    sc.objects.push_back(w);
    return sc;
  };
  auto forward_until_terminal = [&](const sim::Scenario& sc) {
    const sim::Scene scene = sim::make_scene(sc).value();
    const sim::RelationExtractor extractor(scene.objects, symbols);
    const RoleBinding binding = {{"agent", "person"}, {"waypoint", "waypoint"}, {"place", "place"}};
    const VerbMdp mdp(scene, extractor, binding, positive, nullptr, symbols, 30, 0.5, true);
    const int forward = action_index("1000");
    auto s = mdp.initial();
    for (int k = 0; k < 20; ++k) {
      auto t = mdp.step(s, forward);
      if (t.terminal) {
        EXPECT_EQ(t.goal, t.cost == 0.0);
        return t.cost;
      }
      s = std::move(t.next);
    }
    return -1.0;
  };
  EXPECT_DOUBLE_EQ(forward_until_terminal(field(-3)), 30.0);  // the waypoint behind: place first
  EXPECT_DOUBLE_EQ(forward_until_terminal(field(0.8)), 0.0);  // on the way: in order, accepted
}

// Execution starts a verb that is already under way: a machine whose first
// stage never holds, but whose second holds at the start (follow's leader
// starting at the place), is one edge from acceptance at step 0.
TEST(VerbMdp, AnEpisodeStartsAtTheStageItsFirstStateAlreadyHolds) {
  GoField f;
  GoModel& m = f.m;
  const VerbMdp probe(f.scene, f.extractor, f.binding, m.positive, nullptr, m.symbols, 30);
  const State first = probe.initial().lifted;
  ASSERT_FALSE(first.empty());
  auto S = [&](const char* name) { return State({m.symbols.intern(name)}); };
  const Vfsm chain = Vfsm::from_paths(
      {{S("Never(agent)"), State({first.props().front()}), S("Collision(agent,place)")}});
  const VerbMdp mdp(f.scene, f.extractor, f.binding, chain, nullptr, m.symbols, 30);
  const auto s0 = mdp.initial();
  EXPECT_EQ(s0.recognizer.heuristic(), 1);
  EXPECT_EQ(s0.recognizer.positive_nodes().size(), 2u);  // the start and the second stage
}

TEST(VerbMdp, StageHintsBreakTheTieInsideAStage) {
  GoField f(open_field(6, 0));
  GoModel& m = f.m;
  const VerbMdp hinted(f.scene, f.extractor, f.binding, m.positive, nullptr, m.symbols, 30, 0.5, true);
  const VerbMdp plain(f.scene, f.extractor, f.binding, m.positive, nullptr, m.symbols, 30, 0.0, true);
  auto s = hinted.initial();
  const int back_up = action_index("0001"), forward = action_index("1000");
  const auto back = hinted.step(hinted.step(s, back_up).next, back_up).next;
  const auto ahead = hinted.step(hinted.step(s, forward).next, forward).next;
  EXPECT_LT(hinted.potential(ahead), hinted.potential(back));
  EXPECT_LE(hinted.potential(back) - plain.potential(back), 0.5);
}

TEST(VerbMdp, ADistanceHintCountsHowMuchOfTheGapIsClosed) {
  EXPECT_DOUBLE_EQ(distance_hint_share(4, 4), 1.0);
  EXPECT_DOUBLE_EQ(distance_hint_share(1, 4), 0.25);
  EXPECT_DOUBLE_EQ(distance_hint_share(-0.1, 4), 0.0);  // touching
  EXPECT_DOUBLE_EQ(distance_hint_share(6, 4), 1.0);     // farther than at the entry: wholly lacking
  // go's stage hints are "the distance to the place decreases". Two ways
  // towards the place 6 m ahead, both closing at their last step: the faster
  // one has closed more of the gap, so it lacks less of the hints.
  GoField f(open_field(6, 0));
  GoModel& m = f.m;
  const VerbMdp mdp(f.scene, f.extractor, f.binding, m.positive, nullptr, m.symbols, 30, 1.0, true);
  const int forward = action_index("1000"), coast = action_index("0000");
  const auto s0 = mdp.initial();
  const auto fast = mdp.step(mdp.step(mdp.step(s0, forward).next, forward).next, forward).next;
  const auto slow = mdp.step(mdp.step(mdp.step(s0, forward).next, coast).next, coast).next;
  const PropId closing = *m.symbols.find("DistanceDecreased(agent,place)");
  ASSERT_TRUE(fast.lifted.contains(closing));
  ASSERT_TRUE(slow.lifted.contains(closing));
  EXPECT_LT(mdp.potential(fast), mdp.potential(slow));
  EXPECT_LT(mdp.potential(slow), mdp.potential(s0));
}

// The sig machine of `verb` learned from the hard family teacher's
// demonstrations of `count` generated scenarios (seed 5).
Vfsm learned_from_hard_teacher(const char* verb, std::size_t count, SymbolTable& symbols) {
  return learn_vfsm(VfsmKind::kSignature,
                    testing::lifted_teacher_demonstrations(symbols, verb, count, 5, sim::ScenarioFamily::kHard),
                    symbols);
}

// A scenario of `verb`: the agent "person" (at rest at `start`) and two more
// objects.
sim::Scenario person_and_two(const char* verb, sim::ObjectState start, sim::ObjectSpec second,
                             sim::ObjectSpec third) {
  sim::Scenario sc;
  sc.verb = verb;
  sc.objects = {{"person", sim::ObjectClass::kAgent, start, 0.25}, std::move(second), std::move(third)};
  return sc;
}

// An intercept taught by the hard family's teacher (8 scenarios, seed 5)
// and a robot that starts facing away from the enemy (at 155°), which heads
// for a place 5 m beyond it. Counted 0/1, "the distance to the enemy
// decreases" held for any approach however slow: the robot dithered (0.37 m
// closer after 8 actions) and the enemy reached the place first. Measured by
// the gap, the robot closes in at once (1.36 m) and touches the enemy.
TEST(Execute, AnInterceptorStartingFacingAwayClosesInAtOnce) {
  SymbolTable symbols;
  const Vfsm positive = learned_from_hard_teacher("intercept", 8, symbols);
  const sim::Scenario sc = person_and_two(
      "intercept", {10, 10, 3.6}, {"enemy", sim::ObjectClass::kAgent, {16, 9, std::numbers::pi / 2}, 0.25},
      {"place", sim::ObjectClass::kObstacle, {17, 14}, 0.5});
  const RoleBinding binding = {{"agent", "person"}, {"enemy", "enemy"}, {"place", "place"}};
  auto ex = execute(sc, "intercept", binding, positive, nullptr, symbols, ExecuteOptions{});
  ASSERT_TRUE(ex.ok()) << ex.error().describe();
  EXPECT_EQ(ex->verdict.label, Label::kSuccess);
  ASSERT_GT(ex->trajectory.steps.size(), 9u);
  auto distance = [&](std::size_t k) {
    const auto& at = ex->trajectory.steps[k].objects;
    return std::hypot(at[0].x - at[1].x, at[0].y - at[1].y);
  };
  EXPECT_LT(distance(8), distance(0) - 1.0);
}

// go_via taught by the hard family's teacher (20 scenarios, seed 5), the
// robot facing the place 3 m ahead and the waypoint 4 m behind it. Measured
// against the starting gap, the place hint of the stage after the waypoint
// sat at 1 there (the robot 7 m from the place, farther than at the start):
// no direction, and the robot ran out its horizon at the waypoint (neither
// after 98 actions). Measured against the gap at the stage's entry, it
// turns back for the place.
TEST(Execute, AStageEnteredFartherAwayThanTheStartStillLeadsOn) {
  SymbolTable symbols;
  const Vfsm positive = learned_from_hard_teacher("go_via", 20, symbols);
  const sim::Scenario sc = person_and_two(
      "go_via", {10, 10, 0}, {"waypoint", sim::ObjectClass::kObstacle, {6, 10}, 0.5},
      {"place", sim::ObjectClass::kObstacle, {13, 10}, 0.5});
  const RoleBinding binding = {{"agent", "person"}, {"waypoint", "waypoint"}, {"place", "place"}};
  const auto horizon = sim::scene_horizon(sc, "go_via", binding);
  ASSERT_TRUE(horizon.ok()) << horizon.error().describe();
  ExecuteOptions options;
  options.max_actions = horizon->max_actions;
  auto ex = execute(sc, "go_via", binding, positive, nullptr, symbols, options);
  ASSERT_TRUE(ex.ok()) << ex.error().describe();
  EXPECT_EQ(ex->verdict.label, Label::kSuccess);
  EXPECT_TRUE(ex->accepted);
}

TEST(Execute, CancelStopsBeforeTheFirstAction) {
  GoModel m;
  std::atomic<bool> cancel{true};
  auto ex = execute(open_field(), "go", {{"agent", "person"}, {"place", "place"}}, m.positive, nullptr,
                    m.symbols, ExecuteOptions{}, &cancel);
  ASSERT_TRUE(ex.ok());
  EXPECT_TRUE(ex->cancelled);
  EXPECT_EQ(ex->trajectory.steps.size(), 1u);  // the start only
}

TEST(Execute, ABindingToAnUnknownObjectIsAnError) {
  GoModel m;
  auto ex = execute(open_field(), "go", {{"agent", "r2"}, {"place", "place"}}, m.positive, nullptr,
                    m.symbols, ExecuteOptions{});
  ASSERT_FALSE(ex.ok());
  EXPECT_EQ(ex.error().where, "binding.agent");
}

}  // namespace
}  // namespace verbd
