// Tracks: object states per step as a client uploads them (raw positions,
// no Box2D world), and their JSON form. extract_states (relations.h) turns
// them into relational states; the daemon accepts them at the "tracks"
// input level. Plain values; pure functions; thread-safe.
//
// JSON: {"objects": [{"name": "r2", "className": "agent", "radius": 0.25}, …],
//        "frames": [[{"x": 1.0, "y": 2.0, "heading": 0.0, "vx": 0, "vy": 0,
//                     "omega": 0}, …one per object…], …one per step…]}
// in metres and radians; heading, vx, vy, omega default to 0, radius to the
// class's (agent 0.25 m, obstacle 0.5 m).
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "core/qual/result.h"
#include "core/qual/state.h"
#include "core/qual/symbol_table.h"
#include "core/sim/relations.h"

namespace verbd::sim {

struct Tracks {
  std::vector<TrackObject> objects;
  std::vector<std::vector<ObjectState>> frames;  // frames[t][i]: object i at step t
};

// Errors name the field ("frames[3][1].x", "objects[0].className") and say
// what was expected; at most kMaxTrackFrames frames and kMaxTrackObjects
// objects are accepted.
inline constexpr std::size_t kMaxTrackFrames = 100000;
inline constexpr std::size_t kMaxTrackObjects = 64;
Result<Tracks> tracks_from_json(const nlohmann::json& j);
nlohmann::json tracks_to_json(const Tracks& t);

// tracks_from_json checks + extract_states.
Result<Pmts> states_from_tracks(const Tracks& t, SymbolTable& symbols);

}  // namespace verbd::sim
