// Scenario: the starting layout of a WW2D episode (objects and their poses)
// and, for teacher files, the controlled agent's list of actions. Plain
// values in SI units (metres, radians, m/s, rad/s); the teacher files' units
// (0.2 m, π/4) are converted by the YAML reader and writer
// (scenario_yaml.h). Also the JSON form the daemon exchanges. Thread-safe as
// values are.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/qual/proposition.h"
#include "core/qual/result.h"
#include "core/sim/action.h"
#include "core/sim/relations.h"

namespace verbd::sim {

// Side of the square walled room, metres; the room spans [0, kRoomSize]².
inline constexpr double kRoomSize = 25.0;
// Bounds of a scenario object's starting heading (rad), velocity components
// (m/s) and turn rate (rad/s): far past anything physical in the room (the
// robot moves at a few m/s), and inside what the simulator's floats
// and Box2D accept (it aborts on a non-finite angle or velocity).
inline constexpr double kMaxHeading = 1000.0;
inline constexpr double kMaxSpeed = 100.0;
inline constexpr double kMaxTurnRate = 100.0;
inline constexpr double kAgentRadius = 0.25;
inline constexpr double kObstacleRadius = 0.5;

struct ObjectSpec {
  std::string name;
  ObjectClass cls = ObjectClass::kAgent;
  ObjectState start;  // pose and velocities at step 0
  double radius = kAgentRadius;
};

struct ScriptedAction {
  std::string agent;  // the agent that acts (the teacher files: "person")
  Action action;
};

struct Scenario {
  // The verb it was made for ("go", …), from the file name or a `verb` key;
  // decides whether other agents behave as enemies or leaders. May be empty.
  std::string verb;
  std::string source;  // "go.yaml#3": where it was read from, for messages
  std::vector<ObjectSpec> objects;
  std::vector<ScriptedAction> actions;
  std::vector<std::string> warnings;  // recovered input problems

  // Index of the object named `name`, or nullopt.
  std::optional<std::size_t> find(const std::string& name) const;
};

// Checks names (non-empty, distinct), radii (0.05–5 m), positions inside the
// room, finite numbers, and that every action names an agent of the
// scenario and all actions name the same one. Errors name the field
// ("objects[2].x", "actions[4].agent").
Status validate_scenario(const Scenario& s);

// The verbs WW2D knows and their ordered roles (DESIGN.md §2):
// go(agent, place), go_via(agent, waypoint, place), follow(agent, leader,
// place), intercept(agent, enemy, place), avoid(agent, enemy, place),
// meet(agent, other, place).
struct VerbInfo {
  const char* name;
  std::vector<std::string> roles;
};
const std::vector<VerbInfo>& verbs();
const VerbInfo* find_verb(const std::string& name);

// The controlled agent: the agent named by the actions, else an agent named
// "person", else the first agent; nullopt when there is no agent.
std::optional<std::size_t> controlled_agent(const Scenario& s);

// Binds a verb's roles to the scenario's objects: agent = the controlled
// agent; place = the obstacle named "place" (else the only obstacle that is
// not the waypoint); waypoint = the obstacle named "waypoint"; leader,
// enemy, other = the first other agent. Nullopt when some role has no object.
std::optional<RoleBinding> bind_roles(const Scenario& s, const std::string& verb);

// JSON: {"verb", "source", "objects": [{"name", "className", "x", "y",
// "heading", "vx", "vy", "omega", "radius"}], "actions": ["person 1000", …]}
// in SI units. from_json validates and names the offending field.
nlohmann::json scenario_to_json(const Scenario& s);
Result<Scenario> scenario_from_json(const nlohmann::json& j);

}  // namespace verbd::sim
