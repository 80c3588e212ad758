// The execution horizon a scene calls for: how many actions a robot gets to
// carry out a verb when the caller does not say. One rule, used by `verbd
// execute`, `execute-eval`, `teach-experiment` and the daemon's execution
// jobs (through execute_verb, core/plan/execute.h):
//
//  teacher    when WW2D's scripted teacher (teacher.h) knows the verb, can
//             drive the bound agent and its demonstration on this scene
//             (at most kTeacherMaxActions) is a success by the verb's
//             validator: twice the teacher's actions;
//  geometric  otherwise: twice (the agent's way / kCruiseStep + the actions
//             of a half turn from rest), where the way runs from the agent
//             (the object bound to role "agent", else the controlled one)
//             through the bound waypoint (if any) to the bound place, or —
//             without a place role — to the farthest bound object;
//
// both at least kMinHorizon (the horizon before scenes chose it) and at most
// kMaxHorizon (the REST API's bound). Derived from the scene and binding
// only — never from a robot's result —, deterministic, and cheap: one
// teacher episode (a few ms; far below a single planning decision's cost).
// Pure; thread-safe (interns into a SymbolTable of its own).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "core/qual/proposition.h"
#include "core/qual/result.h"
#include "core/sim/scenario.h"

namespace verbd::sim {

inline constexpr std::int32_t kMinHorizon = 30;
inline constexpr std::int32_t kMaxHorizon = 1000;
// Metres per action the geometric bound assumes: the teacher's top speed
// when stopping at a target (2.5 m/s) for one action (0.15 s).
inline constexpr double kCruiseStep = 2.5 * 0.15;

enum class HorizonRule : std::uint8_t { kTeacher, kGeometric };
std::string_view horizon_rule_name(HorizonRule rule);  // "teacher" / "geometric"

struct Horizon {
  std::int32_t max_actions = kMinHorizon;
  HorizonRule rule = HorizonRule::kGeometric;
  std::int32_t teacher_actions = 0;  // the teacher's successful demonstration (rule teacher), else 0
  double way_metres = 0;             // the geometric bound's way (rule geometric), else 0
};

// The horizon of `verb` on `scenario` under `binding` (role → object).
// Errors for an invalid scenario (as make_scene) or a binding naming an
// object the scenario lacks.
Result<Horizon> scene_horizon(const Scenario& scenario, const std::string& verb, const RoleBinding& binding);

}  // namespace verbd::sim
