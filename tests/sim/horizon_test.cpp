// The scene-derived execution horizon: the teacher rule, the geometric rule
// on hand-checked scenes, the bounds, determinism and its errors.
#include "core/sim/horizon.h"

#include <gtest/gtest.h>

#include "core/sim/generator.h"
#include "core/sim/teacher.h"
#include "core/sim/validators.h"
#include "core/sim/world.h"

namespace verbd::sim {
namespace {

// The person at (10, 10) facing +x, the place at (10 + dx, 10 + dy).
Scenario field(double dx, double dy) {
  Scenario s;
  s.verb = "go";
  ObjectSpec person{"person", ObjectClass::kAgent, {}, kAgentRadius};
  person.start.x = 10;
  person.start.y = 10;
  ObjectSpec place{"place", ObjectClass::kObstacle, {}, kObstacleRadius};
  place.start.x = 10 + dx;
  place.start.y = 10 + dy;
  s.objects = {person, place};
  return s;
}

const RoleBinding kGo = {{"agent", "person"}, {"place", "place"}};

std::size_t teacher_actions(const Scenario& s, const std::string& verb, const RoleBinding& b) {
  init_physics();
  auto scene = make_scene(s);
  SymbolTable symbols;
  const RelationExtractor ex(scene->objects, symbols);
  auto t = demonstrate(*scene, verb, b, ex);
  EXPECT_EQ(validate(verb, t->states(), symbols, b)->label, Label::kSuccess);
  return t->actions().size();
}

// The place 8 m behind the agent: the teacher turns round and drives there;
// the horizon is twice its actions.
TEST(SceneHorizon, TwiceTheTeachersActionsWhenItSucceeds) {
  const Scenario s = field(-8, 0);
  auto h = scene_horizon(s, "go", kGo);
  ASSERT_TRUE(h.ok()) << h.error().describe();
  EXPECT_EQ(h->rule, HorizonRule::kTeacher);
  const auto n = teacher_actions(s, "go", kGo);
  EXPECT_EQ(h->teacher_actions, static_cast<std::int32_t>(n));
  EXPECT_GT(n, 15u);  // 8 m and a half turn: more than the old default's half
  EXPECT_EQ(h->max_actions, static_cast<std::int32_t>(2 * n));
  EXPECT_EQ(horizon_rule_name(h->rule), "teacher");
}

// A near place (1 m ahead: touching is 0.75 m): the teacher needs few
// actions, the horizon stays at 30.
TEST(SceneHorizon, NeverBelowThirty) {
  auto h = scene_horizon(field(1, 0), "go", kGo);
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->rule, HorizonRule::kTeacher);
  EXPECT_LT(h->teacher_actions, 15);
  EXPECT_EQ(h->max_actions, kMinHorizon);
}

// A verb WW2D has no teacher for. Hand-checked: under R from rest the agent
// turns with α = 0.4 / (½·0.25²) = 12.8 rad/s², ω damped by 1/(1 + 0.015)
// per 15 ms step; after 5 actions (50 steps) it has turned less than π,
// after 6 about 3.96 rad: a half turn is 6 actions. The way 6 m at 0.375 m
// per action is 16 actions: 2 × (16 + 6) = 44. The way 2 m: 2 × (6 + 6) =
// 24, raised to 30.
TEST(SceneHorizon, GeometricForAVerbWithoutTeacher) {
  auto h = scene_horizon(field(6, 0), "fetch", kGo);
  ASSERT_TRUE(h.ok()) << h.error().describe();
  EXPECT_EQ(h->rule, HorizonRule::kGeometric);
  EXPECT_DOUBLE_EQ(h->way_metres, 6.0);
  EXPECT_EQ(h->max_actions, 44);
  EXPECT_EQ(horizon_rule_name(h->rule), "geometric");
  EXPECT_EQ(scene_horizon(field(2, 0), "fetch", kGo)->max_actions, kMinHorizon);
  // Without a place role: the farthest bound object (here 3-4-5: 5 m → 2 × (14 + 6) = 40).
  auto far = scene_horizon(field(3, 4), "touch", {{"agent", "person"}, {"thing", "place"}});
  ASSERT_TRUE(far.ok());
  EXPECT_DOUBLE_EQ(far->way_metres, 5.0);
  EXPECT_EQ(far->max_actions, 40);
}

// go_via's geometric way runs through the waypoint.
TEST(SceneHorizon, GeometricWayRunsThroughTheWaypoint) {
  Scenario s = field(6, 0);
  ObjectSpec wp{"waypoint", ObjectClass::kObstacle, {}, kObstacleRadius};
  wp.start.x = 10;
  wp.start.y = 14;  // 4 m up, then (6, -4) to the place: 4 + √52 ≈ 11.21 m → 30 + 6 actions
  s.objects.push_back(wp);
  auto h = scene_horizon(s, "visit", {{"agent", "person"}, {"waypoint", "waypoint"}, {"place", "place"}});
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->rule, HorizonRule::kGeometric);
  EXPECT_NEAR(h->way_metres, 4 + std::sqrt(52.0), 1e-12);
  EXPECT_EQ(h->max_actions, 2 * (30 + 6));
}

// A known verb whose teacher cannot drive the bound agent (not the scene's
// controlled one) falls back to the geometric rule.
TEST(SceneHorizon, GeometricWhenTheTeacherCannotDriveTheAgent) {
  Scenario s = field(6, 0);
  ObjectSpec other{"robot", ObjectClass::kAgent, {}, kAgentRadius};
  other.start.x = 16;
  other.start.y = 18;  // 8 m from the place: 2 × (22 + 6)
  s.objects.push_back(other);
  auto h = scene_horizon(s, "go", {{"agent", "robot"}, {"place", "place"}});
  ASSERT_TRUE(h.ok()) << h.error().describe();
  EXPECT_EQ(h->rule, HorizonRule::kGeometric);
  EXPECT_DOUBLE_EQ(h->way_metres, 8.0);
  EXPECT_EQ(h->max_actions, 56);
}

TEST(SceneHorizon, IsDeterministicAndWithinItsBounds) {
  auto scenarios = generate_scenarios("go_via", 5, 2, ScenarioFamily::kHard);
  ASSERT_TRUE(scenarios.ok());
  for (const Scenario& s : *scenarios) {
    const RoleBinding b = *bind_roles(s, "go_via");
    auto a = scene_horizon(s, "go_via", b), again = scene_horizon(s, "go_via", b);
    ASSERT_TRUE(a.ok() && again.ok());
    EXPECT_EQ(a->max_actions, again->max_actions);
    EXPECT_EQ(a->rule, HorizonRule::kTeacher) << s.source;  // the hard family is solvable by construction
    EXPECT_GE(a->max_actions, kMinHorizon);
    EXPECT_LE(a->max_actions, static_cast<std::int32_t>(2 * kTeacherMaxActions));
  }
}

TEST(SceneHorizon, ABindingNamingAMissingObjectIsAnError) {
  auto h = scene_horizon(field(6, 0), "go", {{"agent", "person"}, {"place", "nowhere"}});
  ASSERT_FALSE(h.ok());
  EXPECT_EQ(h.error().where, "binding.place");
}

}  // namespace
}  // namespace verbd::sim
