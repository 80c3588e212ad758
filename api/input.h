// Request-parsing helpers of the route handlers (input.cpp, used by every
// route file): media types, bounded JSON parsing, member checks that name
// the offending field, bindings, ids and pagination. Each check answers the
// Problem a client gets (naming the field), or nothing when the input is
// good. Pure functions; thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/api.h"
#include "api/problem.h"
#include "server/jobs/binding_json.h"

namespace verbd::api::input {

inline constexpr int kMaxPageSize = 500;

// JSON text for a response body (invalid UTF-8 replaced, never thrown).
std::string dump(const nlohmann::json& j);
// A name: a letter, then letters, digits, '-', '_' or '.'; at most 64.
bool valid_name(const std::string& s);
// 1..max letters, digits, '-', '_', '.' or ':' (request ids, idempotency keys).
bool valid_token(const std::string& s, std::size_t max);
// The request's media type, lower case, without parameters.
std::string media_type(const httplib::Request& req);
// JSON, +json, none, or form-urlencoded (what curl --data-binary sends).
bool is_json_type(const std::string& t);

struct Parsed {
  nlohmann::json value;
  std::optional<Problem> problem;
};
// Parses JSON text (bounded nesting); a 400 problem naming `what` otherwise.
Parsed parse_json(const std::string& text, const std::string& what = "request body");
// The body of a call as a JSON object, or a 415/400/422 problem.
std::optional<Problem> json_body(const Call& c, nlohmann::json* out);
// "a, b, c": names for a message.
std::string roles_list(const std::vector<std::string>& roles);
// The call's Idempotency-Key with the request's fingerprint (method, path,
// body hash) into `out`, left empty without the header; a 422 problem for a
// malformed key.
std::optional<Problem> idempotency_of(const Call& c, std::optional<storage::IdempotencyKey>* out);

// A 422 problem for a member of `obj` not in `allowed` (named path.member).
std::optional<Problem> only_members(const nlohmann::json& obj, std::initializer_list<const char*> allowed,
                                    const std::string& path);
std::optional<Problem> expect_object(const nlohmann::json& j, const std::string& path);
// An optional string member; a problem when present but not a string or too long.
std::optional<Problem> opt_string(const nlohmann::json& obj, const char* key, std::optional<std::string>* out,
                                  std::size_t max = 1024);
// {"role": "object", …} → RoleBinding; problems name path.role.
std::optional<Problem> parse_binding(const nlohmann::json& obj, const std::string& path, RoleBinding* out);
// The optional `verbs` (an array of at most `max_verbs` names) and
// `binding` members of a classify or recognition request.
std::optional<Problem> verbs_and_binding(const nlohmann::json& j, std::vector<std::string>* verbs, RoleBinding* binding,
                                         std::size_t max_verbs = 1000);
// A positive decimal id of at most 18 digits.
std::optional<std::int64_t> parse_id(const std::string& s);
// The page_size and page_token query parameters of a list route.
std::optional<Problem> parse_page(const httplib::Request& req, storage::Page* page);
// The next_page_token of a list answer (null on the last page).
nlohmann::json page_token(const std::optional<std::int64_t>& next_after_id);

}  // namespace verbd::api::input
