// Trajectory: a WW2D episode as data — per step the object states (x, y, θ,
// vx, vy, ω), the relational state, the controlled agent's action, and the
// world snapshot from which the episode can be continued exactly. Step 0 is
// the start (no action, no Distance* relations); step k follows action k.
//
// run_episode drives advance() (world.h) step by step, so a trajectory
// continued from any of its snapshots repeats its own steps bit for bit.
// Trajectories are plain values. run_episode is thread-safe for distinct
// outputs once init_physics() ran; the RelationExtractor is shared read-only.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "core/qual/state.h"
#include "core/qual/symbol_table.h"
#include "core/sim/relations.h"
#include "core/sim/tracks.h"
#include "core/sim/world.h"

namespace verbd::sim {

struct TrajectoryStep {
  Action action;                     // the actor's action that led here (0000 at step 0)
  std::vector<ObjectState> objects;  // one per scene object
  State state;                       // the relational state
  WorldSnapshot snapshot;            // exact world state after this step
};

struct Trajectory {
  std::vector<TrackObject> objects;
  std::vector<TrajectoryStep> steps;

  Pmts states() const;                 // the relational states, step 0 first
  Tracks tracks() const;               // the object states per step, as a client uploads them
  std::vector<Action> actions() const; // the actor's actions (steps 1…)
};

// A policy chooses the actor's next action from the episode so far, or
// returns nullopt to end it.
using Policy = std::function<std::optional<Action>(const Scene&, const Trajectory&)>;

// Runs from `start` (the scene's initial snapshot when null) until the
// policy stops or `max_actions` actions ran. `extractor` must have been made
// for scene.objects.
Trajectory run_episode(const Scene& scene, const RelationExtractor& extractor, const Policy& policy,
                       std::size_t max_actions, const WorldSnapshot* start = nullptr);

// Plays a fixed list of actions.
Trajectory replay(const Scene& scene, const RelationExtractor& extractor, const std::vector<Action>& actions,
                  const WorldSnapshot* start = nullptr);

// {"objects": [{"name","className","radius"}], "steps": [{"step", "action",
// "objects": [{"name","x","y","heading","vx","vy","omega"}], "state":
// ["Collision(person,place)", …]}]}
nlohmann::json trajectory_to_json(const Trajectory& t, const SymbolTable& symbols);

}  // namespace verbd::sim
