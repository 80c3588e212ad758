// Views: the JSON the API shows of stored things — a verb, a demonstration,
// a scenario set — written once so that a create, a get, a list and an
// idempotent replay answer the same shape. A role binding is always
// binding_json() (server/jobs/binding_json.h), the one {"role": "object"}
// writer, which the job runner shares. Pure functions; thread-safe.
#pragma once

#include <nlohmann/json.hpp>

#include "server/jobs/binding_json.h"
#include "storage/store.h"

namespace verbd::api {

// {name, roles, created_at, demonstrations, labels: {success, violation,
// neither, unlabelled}} (the counts of the demonstrations by label).
nlohmann::json verb_json(const storage::Verb& v);
// The demonstration with its trace as uploaded when the record holds it.
nlohmann::json demo_json(const storage::Demonstration& d);
// A scenario set as listed: {id, name, scenarios, count, created_at, url}.
nlohmann::json scenario_set_json(const storage::ScenarioSet& s);
// A stored scenario set as POST /v1/scenarios answers a replay of its
// creation: the listed fields, the verb of each stored scenario (null when
// it names none) and no warnings (they are not stored).
nlohmann::json created_scenario_set_json(const storage::ScenarioSet& s);

}  // namespace verbd::api
