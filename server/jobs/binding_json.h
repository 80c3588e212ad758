// The JSON of a role binding, {"role": "object", …}: the one way a binding
// is written in API answers, stored job requests and the demonstrations a
// client uploads (api/views.h uses it for every stored thing it shows).
// Placed in the jobs layer, the lowest one that speaks this JSON, so that
// the job runner and the API share it. Pure function; thread-safe.
#pragma once

#include <nlohmann/json.hpp>

#include "core/qual/proposition.h"

namespace verbd {

inline nlohmann::json binding_json(const RoleBinding& binding) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [role, object] : binding) j[role] = object;
  return j;
}

}  // namespace verbd
