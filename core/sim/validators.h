// Verb validators — the automatic teacher (DESIGN.md §2). Each judges a
// relational trace (a Pmts, step 0 first) under a role binding and returns
// success, violation or neither with the step at which that was decided.
// They read only Collision(·,·) propositions, in either argument order, so
// they work on simulated and uploaded traces alike.
//
//  go(agent, place)             success: reaches the place and stays to the end;
//                               violation: leaves after reaching; else neither.
//  go_via(agent, waypoint, place)  as go, and the place may not be reached
//                               before the waypoint (violation). Both in the
//                               same step counts as in order.
//  follow(agent, leader, place) as go, and the agent may not arrive before the
//                               leader first touches the place (violation).
//                               Arriving in the same step counts as after.
//  intercept(agent, enemy, place) success: touches the enemy before it reaches
//                               the place; violation: the enemy reaches it
//                               first. A touch in the same step as the enemy's
//                               arrival counts as an interception.
//  avoid(agent, enemy, place[, waypoint])  success: reaches the place and never
//                               touches the enemy (nor the waypoint, when the
//                               binding has one) in the whole trace; a touch
//                               = violation, even in the step of arrival.
//  meet(agent, other, place)    success: both are at the place at the end;
//                               violation: the agent leaves the place after
//                               both were at it; else neither.
//
// Decision step: success → the step the final condition began (arrival,
// interception); violation → the offending step; neither → the last step
// (−1 for an empty trace). Pure functions; thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/qual/label.h"
#include "core/qual/proposition.h"
#include "core/qual/result.h"
#include "core/qual/state.h"
#include "core/qual/symbol_table.h"
#include "core/sim/scenario.h"

namespace verbd::sim {

// The verdict's Label is verbd::Label (core/qual/label.h).
struct Verdict {
  Label label = Label::kNeither;
  std::int64_t step = -1;
  friend bool operator==(const Verdict&, const Verdict&) = default;
};

// Errors: unknown verb, or a binding without one of the verb's roles
// (names the role).
Result<Verdict> validate(const std::string& verb, const Pmts& trace, const SymbolTable& symbols,
                         const RoleBinding& binding);

// Every verb whose roles the scenario can bind (bind_roles), in verbs()
// order, with its verdict on the trace.
std::vector<std::pair<std::string, Verdict>> validate_all(const Scenario& scenario, const Pmts& trace,
                                                          const SymbolTable& symbols);

}  // namespace verbd::sim
