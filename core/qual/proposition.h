// Propositions: grounded relations written `Rel(a,b)` — a relation name and
// its comma-separated arguments (an argument may be empty, as in Kerr's
// `Motion(wubble,)`). Strings of another shape (Kerr's handwriting symbols
// such as `(x 3)`) are opaque propositions without arguments.
//
// Role lifting replaces object names by role names under a binding so that a
// model learned with `person` applies to a robot named `r2`; grounding is the
// reverse. All functions here are pure and thread-safe.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/qual/result.h"

namespace verbd {

struct Proposition {
  std::string relation;
  std::vector<std::string> args;

  std::string str() const;  // back to `Rel(a,b)`
};

// Parses `Rel(a,b)`. Errors name the reason: empty relation, missing or extra
// parentheses, characters after the closing parenthesis.
Result<Proposition> parse_proposition(std::string_view text);

// A role binding: ordered (role, object) pairs, e.g. {("agent","person"),
// ("place","place")}. Roles are distinct; objects are distinct (injective).
using RoleBinding = std::vector<std::pair<std::string, std::string>>;

// Checks that roles and objects are non-empty and each appears once.
Status validate_binding(const RoleBinding& binding);

// The one check that a binding names only roles of a verb: kInvalid naming
// "binding.<role>" for the first role that is not one of `roles`, with the
// verb's roles listed ("agent, place") so that the client can correct it.
Status check_roles_of(const std::string& verb, const std::vector<std::string>& roles, const RoleBinding& binding);

// Replaces each argument equal to a bound object by its role. Arguments that
// name no bound object, and opaque propositions, are returned unchanged.
std::string lift_proposition(std::string_view text, const RoleBinding& binding);
// The reverse: replaces each argument equal to a role by its bound object.
std::string ground_proposition(std::string_view text, const RoleBinding& binding);

}  // namespace verbd
