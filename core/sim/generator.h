// Seeded random scenarios per verb, so experiments are not limited to the
// 80 original teacher scenarios. Two families:
//
//  teacher  the originals' shape (an enemy or leader between the agent and
//           the place, a waypoint off the straight path to the place, …)
//           with random distances, directions and headings, everything at
//           least 3 m inside the room's walls. Its layouts are fixed for a
//           (verb, seed, index): stored seeds and experiments rely on them.
//  hard     the whole room but a 1 m margin along the walls; the agent's way
//           (to the place, through the waypoint for go_via) 3 to 9 m; the
//           agent starting with its back half to its first target (the
//           angle between its heading and the bearing of the target at
//           least π/2); go_via's waypoint behind the agent (on the far side
//           from the place) or beyond the place (past it, seen from the
//           agent); avoid's enemy and meet's other agent in the agent's
//           path, follow's leader on it. A layout the scripted teacher
//           (teacher.h) does not solve — its demonstration within
//           kTeacherMaxActions is not a success by the verb's validator —
//           is rejected and drawn again, so every hard scenario is solvable
//           (the scenario then depends on the teacher and Box2D as well).
//
// In both, every pair of objects keeps a minimum separation.
//
// Positions lie on the teacher files' 0.2 m grid and headings on a π/32
// grid, so a generated scenario written as YAML reads back exactly.
// Scenario i of a seed does not depend on how many are generated. Pure
// functions; thread-safe.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/qual/result.h"
#include "core/sim/scenario.h"

namespace verbd::sim {

// Minimum centre distance between any two generated objects, metres.
inline constexpr double kMinSeparation = 1.2;

// The hard family's margin along the walls and its longest way, metres.
inline constexpr double kHardWallMargin = 1.0;
inline constexpr double kHardMinWay = 3.0;
inline constexpr double kHardMaxWay = 9.0;

enum class ScenarioFamily : std::uint8_t {
  kTeacher,  // the teacher files' shape ("teacher")
  kHard,     // the harder layouts above ("hard")
};
// "teacher" / "hard", as the CLI's --family spells them.
std::string_view family_name(ScenarioFamily family);
// The family of a name; nullopt for any other string.
std::optional<ScenarioFamily> parse_family(std::string_view name);
inline const std::vector<std::string> kFamilyNames = {"teacher", "hard"};

// The scenario `index` of the stream `seed` for `verb` (objects named
// person, place, waypoint, enemy as in the teacher files; no actions). The
// two families are independent streams; the source names the family
// ("generated:go:1#7", "generated-hard:go:1#7"). Errors only for an unknown
// verb.
Result<Scenario> generate_scenario(const std::string& verb, std::uint64_t seed, std::uint64_t index,
                                   ScenarioFamily family = ScenarioFamily::kTeacher);

// Scenarios 0 … count−1 of the stream.
Result<std::vector<Scenario>> generate_scenarios(const std::string& verb, std::size_t count, std::uint64_t seed,
                                                 ScenarioFamily family = ScenarioFamily::kTeacher);

}  // namespace verbd::sim
