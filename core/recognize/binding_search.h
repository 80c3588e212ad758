// Binding search: which objects of a trace could play a verb's roles. When
// a client does not say who did it, recognition tries every injective
// assignment of the trace's objects to the roles it left open; the search
// is bounded (kMaxBindings) so that a trace with many objects is refused
// with a clear error instead of running for minutes.
//
// Pure functions; thread-safe.
#pragma once

#include <cstddef>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "core/qual/proposition.h"
#include "core/qual/result.h"

namespace verbd {

// The most (verb, binding) pairs one request or stream may search.
constexpr std::size_t kMaxBindings = 5000;

// Adds to `objects` every argument of the propositions `names` (names that
// do not parse as propositions have none).
void add_objects(const std::vector<std::string>& names, std::set<std::string>& objects);

// The injective assignments of `objects` to `roles`, in lexicographic order.
// Errors (kInvalid, at "binding") when there would be more than `limit` of
// them or fewer objects than roles.
Result<std::vector<RoleBinding>> candidate_bindings(const std::vector<std::string>& roles,
                                                    const std::vector<std::string>& objects,
                                                    std::size_t limit = 10000);

// A verb's name and ordered roles, as the search needs them.
struct VerbRoles {
  std::string verb;
  std::vector<std::string> roles;
};

// Every full binding of each verb's roles (one list per verb, each binding
// in role order) that keeps the roles `given` fixes and assigns the others
// distinct objects of `objects` not used by `given`. A verb whose open roles
// outnumber the free objects gets no binding (it cannot be bound yet).
// Errors (kInvalid, at "binding"): one verb's search would exceed `limit`
// ("verb 'go': …"), or all of them together would — then the message is
// `subject` + " more than <limit> (verb, binding) pairs: give a binding for
// some roles, or fewer verbs" (subject: "the binding search would try").
Result<std::vector<std::vector<RoleBinding>>> search_bindings(const std::vector<VerbRoles>& verbs,
                                                              const RoleBinding& given,
                                                              const std::set<std::string>& objects,
                                                              std::size_t limit, std::string_view subject);

}  // namespace verbd
