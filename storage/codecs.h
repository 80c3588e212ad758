// The text forms of what the store keeps in TEXT columns: role lists, role
// bindings, id lists and timestamps; and relational traces as compact JSON,
// the form files before schema 7 kept (migration 7 reads it; the store now
// keeps the binary form, storage/relational_codec.h).
// Decoders of rows the store wrote itself are lenient (a malformed element
// is skipped) except relational_from_json, which says what is wrong: a trace
// is the one column whose damage would silently change a model.
// Pure functions; thread-safe.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "core/qual/proposition.h"
#include "core/qual/relational_trace.h"
#include "core/qual/result.h"

namespace verbd::storage {

// Compact JSON: {"length":N,"fluents":[["p",start,end],…]}. Errors: kInvalid
// naming "relational" or "relational.fluents".
std::string relational_to_json(const RelationalTrace& trace);
Result<RelationalTrace> relational_from_json(const std::string& text);

// A verb's roles: a JSON array of names, in order.
std::string roles_json(const std::vector<std::string>& roles);
std::vector<std::string> parse_roles(const std::string& text);

// A binding: JSON [[role, object], …] in the given order.
std::string binding_json(const RoleBinding& binding);
RoleBinding parse_binding(const std::string& text);

// Ids: a JSON array of integers.
std::string ids_json(const std::vector<std::int64_t>& ids);
std::vector<std::int64_t> parse_ids(const std::string& text);

// The current time, RFC 3339 in UTC with milliseconds
// ("2026-01-02T03:04:05.678Z"): every stored timestamp.
std::string now_rfc3339();
// `t` in the same form; such strings sort as their times do.
std::string rfc3339(std::chrono::system_clock::time_point t);

}  // namespace verbd::storage
