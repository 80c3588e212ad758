#include "api/problem.h"

#include <httplib.h>

#include <nlohmann/json.hpp>

#include "api/input.h"
#include "storage/store.h"

namespace verbd::api {

Problem Problem::bad_request(std::string detail, std::string field) {
  return {400, "bad-request", std::move(detail), std::move(field)};
}
Problem Problem::invalid(std::string detail, std::string field) {
  return {422, "invalid-field", std::move(detail), std::move(field)};
}
Problem Problem::not_found(std::string detail, std::string field) {
  return {404, "not-found", std::move(detail), std::move(field)};
}
Problem Problem::conflict(std::string detail, std::string field) {
  return {409, "conflict", std::move(detail), std::move(field)};
}
Problem Problem::too_large(std::string detail) { return {413, "body-too-large", std::move(detail), ""}; }

Problem problem_from(const Error& e) {
  switch (e.code) {
    case ErrorCode::kNotFound: return Problem::not_found(e.message, e.where);
    case ErrorCode::kConflict: return Problem::conflict(e.message, e.where);
    case ErrorCode::kInvalid: return Problem::invalid(e.message, e.where);
    case ErrorCode::kReplay: return Problem::conflict(e.message, e.where);
    case ErrorCode::kUnavailable:
      return {503, e.where == storage::kStorageFull ? storage::kStorageFull : "unavailable", e.message, ""};
    case ErrorCode::kInternal: break;
  }
  return {500, "internal", "internal error; the server log has the details (search for the request id)", ""};
}


const char* status_title(int status) {
  switch (status) {
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 406: return "Not Acceptable";
    case 408: return "Request Timeout";
    case 409: return "Conflict";
    case 410: return "Gone";
    case 411: return "Length Required";
    case 413: return "Content Too Large";
    case 414: return "URI Too Long";
    case 415: return "Unsupported Media Type";
    case 416: return "Range Not Satisfiable";
    case 422: return "Unprocessable Content";
    case 429: return "Too Many Requests";
    case 431: return "Request Header Fields Too Large";
    case 500: return "Internal Server Error";
    case 503: return "Service Unavailable";
    default: return status >= 500 ? "Server Error" : "Client Error";
  }
}

nlohmann::json problem_json(const Problem& p, const std::string& instance, const std::string& request_id) {
  nlohmann::json j{{"type", "urn:verbd:problem:" + (p.type.empty() ? std::string("error") : p.type)},
                   {"title", status_title(p.status)},
                   {"status", p.status},
                   {"detail", p.detail},
                   {"instance", instance}};
  if (!p.field.empty()) j["field"] = p.field;
  if (!request_id.empty()) j["request_id"] = request_id;
  return j;
}

std::string problem_body(const Problem& p, const std::string& instance, const std::string& request_id) {
  return input::dump(problem_json(p, instance, request_id));
}

void send_problem(httplib::Response& res, const Problem& p, const std::string& instance,
                  const std::string& request_id) {
  res.status = p.status;
  res.set_content(problem_body(p, instance, request_id), "application/problem+json");
}

}  // namespace verbd::api
