// Seeded random scenarios per verb, so experiments are not limited to the
// 80 original teacher scenarios. Layouts follow the originals' shape (an
// enemy or leader between the agent and the place, a waypoint off the
// straight path to the place, …) with random distances, directions and
// headings; every pair of objects keeps a minimum separation and everything
// stays at least 3 m inside the room's walls.
//
// Positions lie on the teacher files' 0.2 m grid and headings on a π/32
// grid, so a generated scenario written as YAML reads back exactly.
// Scenario i of a seed does not depend on how many are generated. Pure
// functions; thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/qual/result.h"
#include "core/sim/scenario.h"

namespace verbd::sim {

// Minimum centre distance between any two generated objects, metres.
inline constexpr double kMinSeparation = 1.2;

// The scenario `index` of the stream `seed` for `verb` (objects named
// person, place, waypoint, enemy as in the teacher files; no actions).
// Errors only for an unknown verb.
Result<Scenario> generate_scenario(const std::string& verb, std::uint64_t seed, std::uint64_t index);

// Scenarios 0 … count−1 of the stream.
Result<std::vector<Scenario>> generate_scenarios(const std::string& verb, std::size_t count, std::uint64_t seed);

}  // namespace verbd::sim
