// The WW2D world: physics constants at work, determinism, rebuild from a
// snapshot, and the scripted enemy and leader.
#include "core/sim/world.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <thread>
#include <type_traits>

#include "core/sim/trajectory.h"

namespace verbd::sim {
namespace {

static_assert(!std::is_copy_constructible_v<World> && !std::is_copy_assignable_v<World>,
              "a Box2D world must not be copied");
static_assert(std::is_copy_constructible_v<WorldSnapshot>, "snapshots are plain values");

constexpr Action kF{Action::kForward}, kL{Action::kLeft}, kR{Action::kRight}, kB{Action::kBack}, kNone{};

ObjectSpec agent(const char* name, double x, double y, double heading = 0) {
  return {name, ObjectClass::kAgent, {x, y, heading, 0, 0, 0}, kAgentRadius};
}
ObjectSpec obstacle(const char* name, double x, double y) {
  return {name, ObjectClass::kObstacle, {x, y, 0, 0, 0, 0}, kObstacleRadius};
}

Scene scene_of(std::vector<ObjectSpec> objects, std::string verb) {
  Scenario s;
  s.verb = std::move(verb);
  s.objects = std::move(objects);
  auto scene = make_scene(s);
  EXPECT_TRUE(scene.ok()) << (scene.ok() ? "" : scene.error().describe());
  return *scene;
}

std::vector<Action> mixed_actions(std::size_t n) {
  std::vector<Action> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(all_actions()[(i * 7 + 3) % 9]);
  return out;
}

TEST(World, ForwardPushesAlongTheHeading) {
  const Scene scene = scene_of({agent("person", 10, 10, std::numbers::pi / 2), obstacle("place", 20, 20)}, "go");
  const Transition t = advance(scene, initial_snapshot(scene), kF);
  const BodyState& b = t.next.bodies[0];
  EXPECT_NEAR(b.x, 10.0, 1e-4);
  EXPECT_GT(b.y, 10.03);  // ≈ ½·5·0.15² with damping
  EXPECT_NEAR(b.vy, 5.0 * (1 - std::exp(-0.15)), 0.03);
  const Transition back = advance(scene, initial_snapshot(scene), kB);
  EXPECT_LT(back.next.bodies[0].y, 10.0);
}

TEST(World, RightTurnsCounterClockwiseAndLeftClockwise) {
  const Scene scene = scene_of({agent("person", 10, 10), obstacle("place", 20, 20)}, "go");
  EXPECT_GT(advance(scene, initial_snapshot(scene), kR).next.bodies[0].angle, 0.1f);
  EXPECT_LT(advance(scene, initial_snapshot(scene), kL).next.bodies[0].angle, -0.1f);
}

TEST(World, AngularVelocityHalvesEachStepWithoutTurning) {
  const Scene scene = scene_of({agent("person", 10, 10), obstacle("place", 20, 20)}, "go");
  const Transition turned = advance(scene, initial_snapshot(scene), kR);
  const Transition coasted = advance(scene, turned.next, kNone);
  EXPECT_GT(turned.next.bodies[0].omega, 1.0f);
  EXPECT_LT(std::fabs(coasted.next.bodies[0].omega), turned.next.bodies[0].omega * 0.001f);
  // The free-motion model predicts the same (no contacts here).
  const ObjectState predicted =
      predict_free_motion(object_states(initial_snapshot(scene))[0], kAgentRadius, kR);
  EXPECT_NEAR(predicted.heading, turned.next.bodies[0].angle, 1e-4);
  EXPECT_NEAR(predicted.omega, turned.next.bodies[0].omega, 1e-3);
}

TEST(World, TheFreeHeadingIsTheFreeMotionsHeadingBitForBit) {
  for (const Action a : all_actions()) {
    for (const double omega : {0.0, 1.7, -2.3}) {
      const ObjectState s{3, 4, 0.7, 1.2, -0.4, omega};
      EXPECT_EQ(predict_free_heading(s, kAgentRadius, a), predict_free_motion(s, kAgentRadius, a).heading)
          << a.str() << " omega " << omega;
    }
  }
}

TEST(World, WallsKeepAgentsInTheRoom) {
  const Scene scene = scene_of({agent("person", 24, 12.5), obstacle("place", 5, 5)}, "go");
  const Trajectory t = [&] {
    SymbolTable symbols;
    const RelationExtractor ex(scene.objects, symbols);
    return replay(scene, ex, std::vector<Action>(40, kF));
  }();
  for (const TrajectoryStep& s : t.steps) EXPECT_LE(s.objects[0].x, kRoomSize - kAgentRadius + 0.01);
}

TEST(World, SameSnapshotAndActionsGiveBitIdenticalTrajectories) {
  const Scene scene = scene_of({agent("person", 8, 10), agent("enemy", 12, 10, std::numbers::pi),
                                obstacle("place", 14, 10)},
                               "intercept");
  SymbolTable s1, s2;
  const RelationExtractor e1(scene.objects, s1), e2(scene.objects, s2);
  const auto actions = mixed_actions(40);
  const Trajectory a = replay(scene, e1, actions), b = replay(scene, e2, actions);
  ASSERT_EQ(a.steps.size(), b.steps.size());
  for (std::size_t k = 0; k < a.steps.size(); ++k) {
    EXPECT_EQ(a.steps[k].snapshot, b.steps[k].snapshot) << "step " << k;
    EXPECT_EQ(a.steps[k].objects, b.steps[k].objects);
    EXPECT_EQ(a.steps[k].state, b.steps[k].state);
  }
}

TEST(World, RebuildAndContinueMatchesContinuing) {
  const Scene scene = scene_of({agent("person", 8, 10), agent("enemy", 9, 11), obstacle("place", 14, 10)},
                               "intercept");
  SymbolTable symbols;
  const RelationExtractor ex(scene.objects, symbols);
  const auto actions = mixed_actions(30);
  const Trajectory full = replay(scene, ex, actions);
  for (const std::size_t k : {1u, 7u, 15u, 29u}) {
    const std::vector<Action> rest(actions.begin() + static_cast<std::ptrdiff_t>(k), actions.end());
    const Trajectory cont = replay(scene, ex, rest, &full.steps[k].snapshot);
    ASSERT_EQ(cont.steps.size(), full.steps.size() - k);
    for (std::size_t j = 1; j < cont.steps.size(); ++j) {
      EXPECT_EQ(cont.steps[j].snapshot, full.steps[k + j].snapshot) << "from " << k << " step " << j;
      EXPECT_EQ(cont.steps[j].state, full.steps[k + j].state);
    }
  }
}

TEST(World, ARebuiltWorldSteppedTwiceEqualsTwoAdvances) {
  const Scene scene = scene_of({agent("person", 8, 10), obstacle("place", 14, 10)}, "go");
  const WorldSnapshot s0 = initial_snapshot(scene);
  World world(scene, s0);
  EXPECT_EQ(world.snapshot(), s0);  // rebuild restores the floats bit for bit
  world.act(kF);
  EXPECT_EQ(world.snapshot(), advance(scene, s0, kF).next);
}

TEST(World, WorldsOnSeveralThreadsAgree) {
  init_physics();
  const Scene scene = scene_of({agent("person", 8, 10), agent("enemy", 12, 10), obstacle("place", 14, 10)},
                               "avoid");
  const auto actions = mixed_actions(25);
  auto run = [&] {
    WorldSnapshot s = initial_snapshot(scene);
    for (const Action a : actions) s = advance(scene, s, a).next;
    return s;
  };
  WorldSnapshot on_main = run(), on_a, on_b;
  std::thread ta([&] { on_a = run(); }), tb([&] { on_b = run(); });
  ta.join();
  tb.join();
  EXPECT_EQ(on_a, on_main);
  EXPECT_EQ(on_b, on_main);
}

// The enemy, facing its place, thrusts on actions 0, 4, 8, …
TEST(Enemy, ThrustsEveryFourthActionTowardsThePlace) {
  const Scene scene = scene_of({agent("person", 3, 3), agent("enemy", 8, 12), obstacle("place", 16, 12)},
                               "intercept");
  ASSERT_EQ(scene.controllers[1], ControllerKind::kEnemy);
  WorldSnapshot s = initial_snapshot(scene);
  for (int k = 0; k < 12; ++k) {
    const Transition t = advance(scene, s, kNone);
    EXPECT_EQ(t.outcome.actions[1].forward(), k % 4 == 0) << "action " << k;
    EXPECT_FALSE(t.outcome.actions[1].back());
    s = t.next;
  }
  EXPECT_GT(s.bodies[1].x, 8.5f);
  EXPECT_NEAR(s.bodies[1].y, 12.0f, 1e-3f);
}

TEST(Enemy, TurnsTowardsAPlaceBehindIt) {
  const Scene scene = scene_of({agent("person", 3, 3), agent("enemy", 12, 12, 0), obstacle("place", 6, 12)},
                               "avoid");
  WorldSnapshot s = initial_snapshot(scene);
  for (int k = 0; k < 40; ++k) s = advance(scene, s, kNone).next;
  EXPECT_LT(s.bodies[1].x, 11.0f);  // turned round and moved towards x = 6
}

TEST(Enemy, StopsForGoodOnceTheAgentTouchesIt) {
  // The agent sits in the enemy's path; the enemy runs into it.
  const Scene scene = scene_of({agent("person", 9.5, 12), agent("enemy", 8, 12), obstacle("place", 16, 12)},
                               "intercept");
  WorldSnapshot s = initial_snapshot(scene);
  int touched_at = -1;
  for (int k = 0; k < 60; ++k) {
    const Transition t = advance(scene, s, kNone);
    if (touched_at < 0 && t.outcome.collided[0 * 3 + 1]) touched_at = k;
    if (touched_at >= 0 && k > touched_at) {
      EXPECT_FALSE(t.outcome.actions[1].forward()) << "action " << k;
    }
    s = t.next;
  }
  ASSERT_GE(touched_at, 0);
  EXPECT_TRUE(s.scripts[1].intercepted);
  EXPECT_FALSE(s.scripts[1].arrived);
  EXPECT_LT(std::hypot(s.bodies[1].vx, s.bodies[1].vy), 0.05f);
}

TEST(Enemy, StopsWhenTheEnemyTouchesTheAgentFromBehindToo) {
  // The enemy is the one moving into the agent: a touch in either order stops it.
  const Scene scene = scene_of({agent("person", 9.0, 12, std::numbers::pi), agent("enemy", 8, 12),
                                obstacle("place", 16, 12)},
                               "avoid");
  WorldSnapshot s = initial_snapshot(scene);
  for (int k = 0; k < 30; ++k) s = advance(scene, s, kNone).next;
  EXPECT_TRUE(s.scripts[1].intercepted);
}

TEST(Enemy, StopsAtThePlace) {
  const Scene scene = scene_of({agent("person", 3, 3), agent("enemy", 10, 12), obstacle("place", 13, 12)},
                               "intercept");
  WorldSnapshot s = initial_snapshot(scene);
  for (int k = 0; k < 80; ++k) s = advance(scene, s, kNone).next;
  EXPECT_TRUE(s.scripts[1].arrived);
  EXPECT_LT(std::hypot(s.bodies[1].x - 13.0f, s.bodies[1].y - 12.0f), 0.75f);  // still at the place
  EXPECT_LT(std::hypot(s.bodies[1].vx, s.bodies[1].vy), 0.05f);
}

TEST(Leader, IsNotStoppedByTouchesAndStopsAtThePlace) {
  const Scene scene = scene_of({agent("person", 9.5, 12), agent("enemy", 8, 12), obstacle("place", 13, 12)},
                               "follow");
  ASSERT_EQ(scene.controllers[1], ControllerKind::kLeader);
  WorldSnapshot s = initial_snapshot(scene);
  bool touched = false;
  for (int k = 0; k < 100; ++k) {
    const Transition t = advance(scene, s, kNone);
    touched = touched || t.outcome.collided[0 * 3 + 1];
    s = t.next;
  }
  EXPECT_TRUE(touched);
  EXPECT_TRUE(s.scripts[1].arrived);
}

TEST(Scene, ControllersFromTheVerb) {
  const Scene go = scene_of({agent("person", 5, 5), obstacle("place", 8, 8)}, "go");
  EXPECT_EQ(go.controllers, (std::vector<ControllerKind>{ControllerKind::kActor, ControllerKind::kNone}));
  const Scene meet = scene_of({agent("person", 5, 5), agent("enemy", 6, 6), obstacle("place", 8, 8)}, "meet");
  EXPECT_EQ(meet.controllers[1], ControllerKind::kLeader);
  ASSERT_TRUE(meet.place.has_value());
  EXPECT_EQ(*meet.place, 2u);
}

TEST(Scene, RejectsInvalidScenarios) {
  Scenario no_agent;
  no_agent.objects = {obstacle("place", 5, 5)};
  EXPECT_FALSE(make_scene(no_agent).ok());
  Scenario outside;
  outside.objects = {agent("person", 30, 5)};
  auto r = make_scene(outside);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().where, "objects[0].x");
}

}  // namespace
}  // namespace verbd::sim
