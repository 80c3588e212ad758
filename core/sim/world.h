// World: the Wubble World 2-D physics (Box2D 2.4, DESIGN.md §2) — a walled
// 25 × 25 m room without gravity, agents (circles, pushed and turned by the
// 9 actions) and obstacles (sensor circles), plus the scripted agents
// (enemy, leader) that choose their own actions.
//
// Box2D worlds cannot be copied. A World owns one b2World (non-copyable,
// non-movable) built from a Scene and a WorldSnapshot in a fixed creation
// order; snapshot() gives the plain state back. advance() — rebuild, one
// action, snapshot — is the canonical transition: trajectories, the
// teacher, and the planner all step through it, so for one binary the same
// snapshot and actions give bit-identical states wherever they are replayed
// (a world that kept running would differ: Box2D's contact caches).
//
// Threading: a World is used by one thread at a time; different Worlds may
// run on different threads once init_physics() has run once (Box2D fills a
// static contact table on first use). A Scene is immutable after make_scene
// and may be shared by any number of threads and worlds; a World keeps a
// reference to its Scene, which must outlive it.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "core/qual/result.h"
#include "core/sim/action.h"
#include "core/sim/relations.h"
#include "core/sim/scenario.h"

class b2World;
class b2Body;

namespace verbd::sim {

// Physics constants of WW2D (DESIGN.md §2).
struct Physics {
  static constexpr float kTimeStep = 0.015f;        // seconds per Box2D step
  static constexpr int kStepsPerAction = 10;         // one action = 0.15 s
  static constexpr int kVelocityIterations = 8;
  static constexpr int kPositionIterations = 3;
  static constexpr float kAgentDensity = 0.2f;
  static constexpr float kAgentFriction = 0.5f;
  static constexpr float kAgentDamping = 1.0f;       // linear and angular
  static constexpr float kThrustPerMass = 5.0f;      // F/B force = ±5·mass along the heading
  static constexpr float kTorquePerMass = 0.4f;      // L torque −0.4·mass, R +0.4·mass
  static constexpr float kAngularDecay = 0.5f;       // ω factor per step without L or R
  static constexpr int kEnemyThrustPeriod = 4;       // scripted agents thrust every 4th action
};

// Who chooses an object's action.
enum class ControllerKind : std::uint8_t {
  kNone,    // obstacles, and agents without a script: never act
  kActor,   // the controlled agent: acts as told
  kEnemy,   // heads for the place (turning when a predicted turn helps, thrusting every 4th
            // action); brakes for good once the actor touches it (either order) or once its
            // centre is inside the place
  kLeader,  // heads for the place the same way and brakes there; touches do not stop it, and
            // when pushed off the place it heads back
};

// The immutable description of an episode's world: what exists and who
// controls it. Built once per scenario and shared.
struct Scene {
  std::vector<TrackObject> objects;  // names, classes, radii in creation order
  std::vector<ObjectState> start;    // step-0 states, one per object
  std::vector<ControllerKind> controllers;
  std::size_t actor = 0;             // index of the controlled agent
  std::optional<std::size_t> place;  // the scripted agents' goal, when there is one
  std::string verb;                  // the scenario's verb (may be empty)
};

// Validates the scenario and derives the controllers: the controlled agent
// (controlled_agent()) is the actor; other agents are leaders for
// follow/meet, enemies otherwise; they head for the obstacle bound to
// `place`. Errors for an invalid scenario or one without an agent.
Result<Scene> make_scene(const Scenario& scenario);

// An agent's state after one action of `a` on the contact-free model: the
// same force, torque, decay and damping as World::act and Box2D's
// integrator, without walls or other bodies. Used by the scripted agents and
// the teacher to look ahead cheaply. Pure; thread-safe.
ObjectState predict_free_motion(const ObjectState& s, double radius, Action a);
// predict_free_motion(s, radius, a).heading, bit for bit, without the
// translation (the heading never depends on it): what the scripted agents'
// turning rule needs, at a sixth of the cost (no trigonometry).
double predict_free_heading(const ObjectState& s, double radius, Action a);

// The plain, copyable state from which a World is rebuilt exactly. Floats
// are Box2D's own values, so a rebuild restores them bit for bit.
struct BodyState {
  float x = 0, y = 0, angle = 0, vx = 0, vy = 0, omega = 0;
  friend bool operator==(const BodyState&, const BodyState&) = default;
};
struct ScriptState {
  bool intercepted = false;  // an enemy touched by the actor
  bool arrived = false;      // a scripted agent that reached the place
  friend bool operator==(const ScriptState&, const ScriptState&) = default;
};
struct WorldSnapshot {
  std::vector<BodyState> bodies;     // one per scene object
  std::vector<ScriptState> scripts;  // one per scene object
  std::int64_t actions_done = 0;     // actions since step 0 (scripted agents' clock)
  friend bool operator==(const WorldSnapshot&, const WorldSnapshot&) = default;
};

WorldSnapshot initial_snapshot(const Scene& scene);
// Object states (doubles) of a snapshot, for relations and output.
std::vector<ObjectState> object_states(const WorldSnapshot& snapshot);

// Fills Box2D's static contact-function table by stepping a tiny world.
// Call once on the main thread before worlds run on worker threads;
// further calls do nothing. Thread-safe (std::call_once).
void init_physics();

// What one action did.
struct ActionOutcome {
  CollisionMatrix collided;     // n × n: touched at any of the action's substeps
  std::vector<Action> actions;  // the action each object took (0000 for obstacles)
};

class World {
 public:
  World(const Scene& scene, const WorldSnapshot& snapshot);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;
  World(World&&) = delete;
  World& operator=(World&&) = delete;

  // Runs one action: the actor takes `actor_action`, scripted agents choose
  // theirs, then kStepsPerAction Box2D steps; updates the scripts' state.
  ActionOutcome act(Action actor_action);
  WorldSnapshot snapshot() const;

 private:
  Action scripted_action(std::size_t i) const;
  const Scene& scene_;
  std::unique_ptr<b2World> world_;
  std::vector<b2Body*> bodies_;  // by object index; owned by world_
  std::vector<ScriptState> scripts_;
  std::int64_t actions_done_ = 0;
};

// The canonical transition: rebuild from `from`, act, snapshot.
struct Transition {
  WorldSnapshot next;
  ActionOutcome outcome;
};
Transition advance(const Scene& scene, const WorldSnapshot& from, Action actor_action);

}  // namespace verbd::sim
