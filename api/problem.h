// Problem: an RFC 9457 `application/problem+json` error response — status,
// a stable type, a title, a detail a user can act on, and the path of the
// offending field ("trace.fluents[3].end", "binding.agent") when the error
// is about one. Plain value; thread-safe as values are.
//
// problem_from() is the one place where an Error (core/qual/result.h) of
// any layer becomes an HTTP status: routes return problem_from(e) for
// every error they do not answer in their own words.
#pragma once

#include <string>

#include <nlohmann/json_fwd.hpp>

#include "core/qual/result.h"

namespace httplib {
struct Response;
}

namespace verbd::api {

struct Problem {
  int status = 500;
  std::string type;    // short slug: "malformed-json", "not-found", …
  std::string detail;  // what went wrong and what was expected
  std::string field;   // path of the offending field; empty when none

  static Problem bad_request(std::string detail, std::string field = {});
  static Problem invalid(std::string detail, std::string field = {});  // 422
  static Problem not_found(std::string detail, std::string field = {});
  static Problem conflict(std::string detail, std::string field = {});
  static Problem too_large(std::string detail);
};

// An Error as a problem: kInvalid → 422, kNotFound → 404, kConflict and
// kReplay → 409, kUnavailable → 503, kInternal → 500 with a generic detail
// (internal messages are for the log, not the client). `where` becomes the
// problem's field.
Problem problem_from(const Error& e);

// The reason phrase of a status ("Unprocessable Content").
const char* status_title(int status);

// Writes the problem as the response body with its status. `instance` is the
// request path; `request_id` is echoed in the body.
void send_problem(httplib::Response& res, const Problem& p, const std::string& instance,
                  const std::string& request_id);

// The JSON of a problem (for tests and the OpenAPI examples).
nlohmann::json problem_json(const Problem& p, const std::string& instance, const std::string& request_id);

// The problem's JSON as the body of an answer. The path (`instance`) and a
// detail may quote the client's bytes, which need not be UTF-8 (`%FF` decodes
// to 0xFF): those are written as U+FFFD instead of throwing.
std::string problem_body(const Problem& p, const std::string& instance, const std::string& request_id);

}  // namespace verbd::api
