// Offline recognition, as POST /v1/recognize answers it: if and when each
// verb of a target happened in a whole trace, and which objects did it.
//
// For every (verb, binding) pair of the binding search (core/recognize/
// binding_search.h; the request's binding fixes some roles) the trace is
// lifted under the binding and run through the verb's positive and negative
// machines. Then, per pair that found occurrences, the contact rule
// (core/recognize/contact_rule.h) judges the *whole* trace under that
// binding, exactly as recognize-eval scores a trace: when a contact over the
// verb's roles that no training demonstration held appears in it (and does
// not hold at every step: the scene), none of that pair's occurrences is
// reported; each goes to "rejected" instead, with the contact. Violations are
// not judged by the rule. Last, among rival assignments of the same objects
// (same verb, kind and steps) only those that fit the demonstrations best
// are reported (core/recognize/attribution.h). So with a full binding the
// verb is recognized (occurrences non-empty) exactly when recognize-eval
// would count the trace as recognized, given the same machine and training.
//
// Pure function of its inputs; thread-safe (the snapshot is only read).
#pragma once

#include <nlohmann/json.hpp>

#include "api/recognition_models.h"
#include "core/qual/result.h"
#include "core/learn/training.h"
#include "core/qual/relational_trace.h"
#include "storage/codecs.h"

namespace verbd::api {

// The answer:
//   {"occurrences":[{"verb","binding","start","end"}],
//    "violations":[{"verb","binding","start","step"}],
//    "rejected":[{"verb","binding","start","end","contact"}],  // contact: the trace's proposition
//    "bindings_searched"}.
// Errors (kInvalid): at binding.<role> for an object not in the trace, at
// binding when the search would be too large (kMaxBindings).
// How many (verb, binding) pairs recognize_trace would run (each over the
// whole trace), so that a route can bound the work first; its errors.
Result<std::size_t> recognition_pairs(const RecognitionTarget& target, const RelationalTrace& trace);

Result<nlohmann::json> recognize_trace(const RecognitionSnapshot& snap, const RecognitionTarget& target,
                                       const RelationalTrace& trace);

}  // namespace verbd::api
