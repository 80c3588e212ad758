#include "api/api.h"

#include <httplib.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <regex>

#include "api/graphviz.h"
#include "api/input.h"
#include "api/sse.h"
#include "core/qual/lisp_reader.h"
#include "core/sim/validators.h"
#include "storage/relational_trace.h"

namespace verbd::api {

// Request-parsing helpers, shared with the other route files (input.h).
namespace input {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

// What the pre-routing handler learns about a request, for the handlers and
// the logger that run later on the same server thread.
struct RequestContext {
  bool active = false;
  std::string id;
  std::string route = "unmatched";
  Clock::time_point start;
};
thread_local RequestContext tl_request;

constexpr std::size_t kMaxJsonDepth = 64;

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

std::string new_request_id() {
  thread_local std::mt19937_64 rng{std::random_device{}()};
  char buf[33];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(rng()),
                static_cast<unsigned long long>(rng()));
  return buf;
}

bool valid_token(const std::string& s, std::size_t max) {
  if (s.empty() || s.size() > max) return false;
  return std::all_of(s.begin(), s.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == ':';
  });
}

bool valid_name(const std::string& s) {
  if (s.empty() || s.size() > 64 || !std::isalpha(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '-' || c == '_' || c == '.';
  });
}

std::string media_type(const httplib::Request& req) {
  std::string ct = req.get_header_value("Content-Type");
  ct = ct.substr(0, ct.find(';'));
  while (!ct.empty() && ct.back() == ' ') ct.pop_back();
  std::transform(ct.begin(), ct.end(), ct.begin(), [](unsigned char c) { return std::tolower(c); });
  return ct;
}

bool is_json_type(const std::string& t) {
  // curl --data-binary sends form-urlencoded unless told otherwise: accept it
  // as JSON rather than fail a first session on a header.
  return t.empty() || t == "application/json" || (t.size() > 5 && t.ends_with("+json")) ||
         t == "application/x-www-form-urlencoded";
}

// Rejects nesting deeper than kMaxJsonDepth before parsing (a cheap scan
// that ignores brackets inside strings).
bool too_deep(const std::string& text) {
  std::size_t depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) return true;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return false;
}

Parsed parse_json(const std::string& text, const std::string& what) {
  if (text.empty()) return {json(), Problem::bad_request("the " + what + " is empty; expected a JSON object")};
  if (too_deep(text)) {
    return {json(), Problem::bad_request("the " + what + " nests deeper than " + std::to_string(kMaxJsonDepth) + " levels")};
  }
  try {
    return {json::parse(text), std::nullopt};
  } catch (const json::parse_error& e) {
    std::string m = e.what();
    const auto colon = m.find("parse error");
    if (colon != std::string::npos) m = m.substr(colon);
    return {json(), Problem{400, "malformed-json", "the " + what + " is not valid JSON: " + m, ""}};
  }
}

std::optional<Problem> only_members(const json& obj, std::initializer_list<const char*> allowed, const std::string& path) {
  for (const auto& [k, v] : obj.items()) {
    if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return k == a; })) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      return Problem::invalid("unknown member; expected: " + list, path.empty() ? k : path + "." + k);
    }
  }
  return std::nullopt;
}

std::optional<Problem> expect_object(const json& j, const std::string& path) {
  if (!j.is_object()) return Problem::invalid(std::string("expected a JSON object, got ") + j.type_name(), path);
  return std::nullopt;
}

// Reads an optional string member; a problem when present but not a string.
std::optional<Problem> opt_string(const json& obj, const char* key, std::optional<std::string>* out,
                                  std::size_t max) {
  if (!obj.contains(key) || obj[key].is_null()) return std::nullopt;
  if (!obj[key].is_string()) return Problem::invalid(std::string("expected a string, got ") + obj[key].type_name(), key);
  if (obj[key].get_ref<const std::string&>().size() > max) {
    return Problem::invalid("longer than " + std::to_string(max) + " bytes", key);
  }
  *out = obj[key].get<std::string>();
  return std::nullopt;
}

// A binding object {"role": "object", …} → RoleBinding (sorted by role).
std::optional<Problem> parse_binding(const json& obj, const std::string& path, RoleBinding* out) {
  if (!obj.is_object()) {
    return Problem::invalid(std::string("expected an object mapping roles to object names, got ") + obj.type_name(), path);
  }
  for (const auto& [role, object] : obj.items()) {
    if (!valid_name(role)) return Problem::invalid("role names are 1-64 letters, digits, '-', '_' or '.'", path + "." + role);
    if (!object.is_string() || object.get_ref<const std::string&>().empty() ||
        object.get_ref<const std::string&>().size() > 256) {
      return Problem::invalid("expected the name of an object (a non-empty string of at most 256 bytes)", path + "." + role);
    }
    out->emplace_back(role, object.get<std::string>());
  }
  if (auto s = validate_binding(*out); !s) return Problem::invalid(s.error().message, path);
  return std::nullopt;
}

json binding_json(const RoleBinding& b) {
  json j = json::object();
  for (const auto& [role, object] : b) j[role] = object;
  return j;
}

json verb_json(const storage::Verb& v) {
  return {{"name", v.name}, {"roles", v.roles}, {"created_at", v.created_at}, {"demonstrations", v.demonstrations}};
}

json demo_json(const storage::Demonstration& d) {
  json j{{"id", d.id},
         {"verb", d.verb},
         {"source", storage::source_name(d.source)},
         {"label", d.label ? json(storage::label_name(*d.label)) : json(nullptr)},
         {"binding", binding_json(d.binding)},
         {"trace_format", d.trace_format},
         {"steps", d.steps},
         {"fluents", d.fluents},
         {"scenario", d.scenario ? json(*d.scenario) : json(nullptr)},
         {"created_at", d.created_at},
         {"updated_at", d.updated_at}};
  if (d.trace_json) j["trace"] = json::parse(*d.trace_json, nullptr, false);
  return j;
}

std::string roles_list(const std::vector<std::string>& roles) {
  std::string out;
  for (const auto& r : roles) out += (out.empty() ? "" : ", ") + r;
  return out;
}

std::optional<storage::IdempotencyKey> idempotency_of(const Call& c, std::optional<Problem>* problem) {
  if (!c.req.has_header("Idempotency-Key")) return std::nullopt;
  const auto key = c.req.get_header_value("Idempotency-Key");
  if (!valid_token(key, 200)) {
    *problem = Problem::invalid("Idempotency-Key must be 1-200 letters, digits, '-', '_', '.' or ':'", "Idempotency-Key");
    return std::nullopt;
  }
  return storage::IdempotencyKey{key, c.req.method + " " + c.req.path + " " + sha256_hex(c.body)};
}

// The regex cpp-httplib matches for an OpenAPI path template.
std::string route_regex(const std::string& path) {
  std::string out;
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (path[i] == '{') {
      i = path.find('}', i);
      out += "([^/:]+)";
    } else if (std::string_view(".+*?()[]^$|\\").find(path[i]) != std::string_view::npos) {
      out += '\\';
      out += path[i];
    } else {
      out += path[i];
    }
  }
  return out;
}

std::optional<std::int64_t> parse_id(const std::string& s) {
  if (s.empty() || s.size() > 18 || !std::all_of(s.begin(), s.end(), ::isdigit)) return std::nullopt;
  return std::stoll(s);
}

std::optional<Problem> parse_page(const httplib::Request& req, storage::Page* page) {
  if (req.has_param("page_size")) {
    auto n = parse_id(req.get_param_value("page_size"));
    if (!n || *n < 1 || *n > kMaxPageSize) {
      return Problem::invalid("page_size must be an integer in [1, " + std::to_string(kMaxPageSize) + "]", "page_size");
    }
    page->size = static_cast<std::int32_t>(*n);
  }
  if (req.has_param("page_token")) {
    const auto v = req.get_param_value("page_token");
    std::optional<std::int64_t> after;
    if (v.size() > 1 && v[0] == 'p') after = parse_id(v.substr(1));
    if (!after) return Problem::invalid("not a page token returned by this route", "page_token");
    page->after_id = *after;
  }
  return std::nullopt;
}

nlohmann::json page_token(const std::optional<std::int64_t>& next_after_id) {
  return next_after_id ? json("p" + std::to_string(*next_after_id)) : json(nullptr);
}

}  // namespace input
using namespace input;

Reply Reply::json(int status, const nlohmann::json& j) {
  Reply r;
  r.status = status;
  r.body = dump(j);
  return r;
}

Reply Reply::fail(Problem p) {
  Reply r;
  r.problem = std::move(p);
  return r;
}

// ---------------------------------------------------------------- setup

Api::Api(storage::Store& store, ApiOptions options)
    : store_(store),
      options_(std::move(options)),
      classifier_(store),
      recognizers_(store),
      streams_(options_.streams),
      executions_(store, options_.executions),
      openapi_(openapi_document()) {
  codecs_.set_limits(options_.trace_limits);
  using C = const Call&;
  add("POST", "/v1/verbs", [this](C c) { return create_verb(c); });
  add("GET", "/v1/verbs", [this](C c) { return list_verbs(c); });
  add("GET", "/v1/verbs/{verb}", [this](C c) { return get_verb(c); });
  add("DELETE", "/v1/verbs/{verb}", [this](C c) { return delete_verb(c); });
  add("GET", "/v1/verbs/{verb}/model", [this](C c) { return get_model(c); });
  add("GET", "/v1/verbs/{verb}/model/versions", [this](C c) { return list_model_versions(c); });
  add("POST", "/v1/verbs/{verb}/demonstrations", [this](C c) { return create_demonstration(c); });
  add("GET", "/v1/verbs/{verb}/demonstrations", [this](C c) { return list_demonstrations(c); });
  add("POST", "/v1/verbs/{verb}:import", [this](C c) { return import_lisp(c); });
  add("GET", "/v1/demonstrations/{id}", [this](C c) { return get_demonstration(c); });
  add("DELETE", "/v1/demonstrations/{id}", [this](C c) { return delete_demonstration(c); });
  add("PUT", "/v1/demonstrations/{id}/label", [this](C c) { return set_label(c); });
  add("POST", "/v1/classify", [this](C c) { return classify(c); });
  add("POST", "/v1/recognize", [this](C c) { return recognize(c); });
  add("POST", "/v1/streams", [this](C c) { return create_stream(c); });
  add("GET", "/v1/streams/{id}", [this](C c) { return get_stream(c); });
  add("DELETE", "/v1/streams/{id}", [this](C c) { return delete_stream(c); });
  add("POST", "/v1/streams/{id}/states", [this](C c) { return post_states(c); });
  add("GET", "/v1/streams/{id}/events", [this](C c) { return stream_events(c); });
  add("POST", "/v1/scenarios", [this](C c) { return create_scenarios(c); });
  add("GET", "/v1/scenarios", [this](C c) { return list_scenarios(c); });
  add("GET", "/v1/scenarios/{id}", [this](C c) { return get_scenarios(c); });
  add("POST", "/v1/verbs/{verb}/executions", [this](C c) { return create_execution(c); });
  add("POST", "/v1/verbs/{verb}/episodes", [this](C c) { return create_episode(c); });
  add("GET", "/v1/verbs/{verb}/episodes", [this](C c) { return list_episodes(c); });
  add("GET", "/v1/executions", [this](C c) { return list_executions(c); });
  add("GET", "/v1/executions/{id}", [this](C c) { return get_execution(c); });
  add("GET", "/v1/executions/{id}/events", [this](C c) { return execution_events(c); });
  add("POST", "/v1/executions/{id}:cancel", [this](C c) { return cancel_execution(c); });
  add("GET", "/v1/openapi.json", [this](C c) { return openapi_doc(c); }, false);
  add("GET", "/livez", [this](C c) { return livez(c); }, false);
  add("GET", "/readyz", [this](C c) { return readyz(c); }, false);
  add("GET", "/metrics", [this](C c) { return metrics_text(c); }, false);
}

void Api::add(std::string method, std::string path, std::function<Reply(const Call&)> handler, bool needs_auth) {
  routes_.push_back({std::move(method), std::move(path), needs_auth, std::move(handler)});
}

void Api::log(LogLevel level, nlohmann::json record) const {
  if (options_.log && level >= options_.log_level) options_.log(level, record);
}

void Api::install(httplib::Server& server) {
  const std::size_t max_body = options_.max_body_bytes;
  // Content-Length is checked here as well; httplib itself would first read
  // and discard an oversized body.
  server.set_payload_max_length(max_body);

  server.set_pre_routing_handler([this, max_body](const httplib::Request& req, httplib::Response& res) {
    auto& ctx = tl_request;
    ctx.active = true;
    ctx.start = Clock::now();
    ctx.route = "unmatched";
    const auto given = req.get_header_value("X-Request-ID");
    ctx.id = valid_token(given, 128) ? given : new_request_id();
    res.set_header("X-Request-ID", ctx.id);
    if (draining()) res.set_header("Connection", "close");

    auto reject = [&](const Problem& p) {
      // The body (if any) is left unread: the connection cannot be reused.
      res.set_header("Connection", "close");
      send_problem(res, p, req.path, ctx.id);
      return httplib::Server::HandlerResponse::Handled;
    };
    const bool chunked = req.get_header_value("Transfer-Encoding").find("chunked") != std::string::npos;
    const bool has_length = req.has_header("Content-Length");
    std::uint64_t length = 0;
    if (has_length) {
      const auto v = req.get_header_value("Content-Length");
      if (v.empty() || v.size() > 19 || !std::all_of(v.begin(), v.end(), ::isdigit)) {
        return reject(Problem::bad_request("Content-Length is not a number", "Content-Length"));
      }
      length = std::stoull(v);
    }
    const bool takes_body = req.method == "POST" || req.method == "PUT" || req.method == "PATCH";
    if (!takes_body && (chunked || length > 0)) {
      return reject(Problem::bad_request(req.method + " requests take no body"));
    }
    if (length > max_body) {
      return reject(Problem::too_large("the request body is " + std::to_string(length) + " bytes; at most " +
                                       std::to_string(max_body) + " are accepted"));
    }
    if (media_type(req).starts_with("multipart/")) {
      return reject(Problem{415, "unsupported-media-type", "multipart bodies are not accepted; send JSON", ""});
    }
    if (options_.keys.enabled() && !(req.path == "/livez" || req.path == "/readyz" || req.path == "/metrics" ||
                                     req.path == "/v1/openapi.json")) {
      const auto auth = req.get_header_value("Authorization");
      Access access = Access::kNone;
      if (auth.size() > 7 && auth.compare(0, 7, "Bearer ") == 0) access = options_.keys.check(auth.substr(7));
      if (access == Access::kNone) {
        res.set_header("WWW-Authenticate", "Bearer realm=\"verbd\"");
        return reject(Problem{401, "unauthenticated",
                              auth.empty() ? "this server requires `Authorization: Bearer <key>`"
                                           : "the bearer key is not valid",
                              "Authorization"});
      }
      if (access == Access::kRead && req.method != "GET" && req.method != "HEAD") {
        return reject(Problem{403, "forbidden", "this key is read-only; writes need a write key", "Authorization"});
      }
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });

  // Any error status without a body (404 of an unknown path, 400 of a broken
  // request line, 413 from httplib) becomes a problem document.
  server.set_error_handler(httplib::Server::HandlerWithResponse([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    Problem p{res.status, res.status == 404 ? "not-found" : "http-error", "", ""};
    if (res.status == 404) p.detail = "no route for " + req.method + " " + req.path + "; see /v1/openapi.json";
    else p.detail = status_title(res.status);
    send_problem(res, p, req.path, tl_request.active ? tl_request.id : "");
    return httplib::Server::HandlerResponse::Handled;
  }));

  server.set_exception_handler([this](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) {
    std::string what = "unknown exception";
    try {
      if (ep) std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    log(LogLevel::kError, {{"msg", "unhandled exception"}, {"request_id", tl_request.id}, {"error", what},
                           {"method", req.method}, {"path", req.path}});
    res.headers.clear();
    res.set_header("X-Request-ID", tl_request.id);
    send_problem(res, Problem{500, "internal", "internal error; the server log has the details (request id " +
                                                   tl_request.id + ")", ""},
                 req.path, tl_request.id);
  });

  server.set_logger([this](const httplib::Request& req, const httplib::Response& res) {
    auto& ctx = tl_request;
    const double seconds =
        ctx.active ? std::chrono::duration<double>(Clock::now() - ctx.start).count() : 0.0;
    const std::string route = ctx.active ? ctx.route : "unparsed";
    metrics_.observe(route, req.method, res.status, seconds);
    const LogLevel level = res.status == 500 ? LogLevel::kError : res.status >= 500 ? LogLevel::kWarn : LogLevel::kInfo;
    if (options_.log && level >= options_.log_level) {
      log(level, {{"msg", "request"}, {"request_id", ctx.id}, {"method", req.method}, {"path", req.path},
                  {"route", route}, {"status", res.status}, {"duration_ms", seconds * 1000.0},
                  {"remote", req.remote_addr}});
    }
    ctx.active = false;
  });

  const std::size_t limit = max_body;
  for (const auto& route : routes_) {
    const auto pattern = route_regex(route.path);
    const auto* r = &route;
    auto run = [this, r](const httplib::Request& req, httplib::Response& res, const std::string& body) {
      tl_request.route = r->path;
      Reply reply = r->handler(Call{req, body, tl_request.id});
      if (reply.raw) {
        for (const auto& [k, v] : reply.headers) res.set_header(k, v);
        reply.raw(res);
        return;
      }
      if (reply.problem) {
        send_problem(res, *reply.problem, req.path, tl_request.id);
        if (reply.problem->status == 500) {
          log(LogLevel::kError, {{"msg", "request failed"}, {"request_id", tl_request.id},
                                 {"detail", reply.problem->detail}});
        }
      } else {
        res.status = reply.status;
        res.set_content(reply.body, reply.content_type);
      }
      for (const auto& [k, v] : reply.headers) res.set_header(k, v);
    };
    if (route.method == "GET") {
      server.Get(pattern, [run](const httplib::Request& req, httplib::Response& res) { run(req, res, std::string()); });
      continue;
    }
    if (route.method == "DELETE") {
      // A content-reader handler, so that it is tried before the catch-all
      // below; the reader is not called: DELETE bodies are refused before
      // routing.
      server.Delete(pattern, [run](const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&) {
        run(req, res, std::string());
      });
      continue;
    }
    auto h = [run, limit](const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& reader) {
      // Without Content-Length or Transfer-Encoding a request has no body
      // (RFC 9112 §6.3); cpp-httplib would read one until the connection
      // closed or timed out (`curl -X PUT` sends neither).
      if (!req.has_header("Content-Length") && !req.has_header("Transfer-Encoding")) {
        run(req, res, std::string());
        return;
      }
      std::string body;
      bool too_large = false;
      const bool ok = reader([&](const char* data, std::size_t n) {
        if (body.size() + n > limit) {
          too_large = true;
          return false;
        }
        body.append(data, n);
        return true;
      });
      if (!ok) {
        res.set_header("Connection", "close");
        if (too_large) {
          send_problem(res, Problem::too_large("the request body is larger than " + std::to_string(limit) +
                                               " bytes (counted after decompression)"),
                       req.path, tl_request.id);
        } else if (res.status == 415) {
          send_problem(res, Problem{415, "unsupported-media-type",
                                    "unsupported Content-Encoding; use gzip, deflate, br or none", "Content-Encoding"},
                       req.path, tl_request.id);
        } else {
          send_problem(res, Problem::bad_request("the request body could not be read (broken chunked encoding, "
                                                 "corrupt compression or early end)"),
                       req.path, tl_request.id);
        }
        return;
      }
      run(req, res, body);
    };
    if (route.method == "POST") server.Post(pattern, h);
    else if (route.method == "PUT") server.Put(pattern, h);
  }

  // Unknown POST/PUT/PATCH/DELETE targets answer without reading the body,
  // so an unbounded body sent to a wrong path is not read either.
  auto unrouted = [this](const httplib::Request& req, httplib::Response& res, const httplib::ContentReader&) {
    std::string allowed;
    for (const auto& r : routes_) {
      if (std::regex_match(req.path, std::regex(route_regex(r.path))) && allowed.find(r.method) == std::string::npos) {
        allowed += (allowed.empty() ? "" : ", ") + r.method;
      }
    }
    res.set_header("Connection", "close");
    if (!allowed.empty()) {
      res.set_header("Allow", allowed);
      send_problem(res, Problem{405, "method-not-allowed", req.method + " is not allowed on " + req.path +
                                                               "; allowed: " + allowed, ""},
                   req.path, tl_request.id);
    } else {
      send_problem(res, Problem::not_found("no route for " + req.method + " " + req.path + "; see /v1/openapi.json"),
                   req.path, tl_request.id);
    }
  };
  server.Post(".*", unrouted);
  server.Put(".*", unrouted);
  server.Patch(".*", unrouted);
  server.Delete(".*", unrouted);
}

// ---------------------------------------------------------------- verbs

Reply Api::create_verb(const Call& c) {
  if (!is_json_type(media_type(c.req))) {
    return Reply::fail({415, "unsupported-media-type", "send the verb as application/json", "Content-Type"});
  }
  auto p = parse_json(c.body);
  if (p.problem) return Reply::fail(*p.problem);
  const json& j = p.value;
  if (auto e = expect_object(j, "")) return Reply::fail(*e);
  if (auto e = only_members(j, {"name", "roles"}, "")) return Reply::fail(*e);
  if (!j.contains("name")) return Reply::fail(Problem::invalid("missing member", "name"));
  if (!j["name"].is_string() || !valid_name(j["name"].get<std::string>())) {
    return Reply::fail(Problem::invalid("a verb name is 1-64 characters: a letter, then letters, digits, '-', '_' or '.'", "name"));
  }
  std::vector<std::string> roles;
  if (j.contains("roles")) {
    if (!j["roles"].is_array()) return Reply::fail(Problem::invalid(std::string("expected an array of role names, got ") + j["roles"].type_name(), "roles"));
    if (j["roles"].size() > 16) return Reply::fail(Problem::invalid("at most 16 roles", "roles"));
    for (std::size_t i = 0; i < j["roles"].size(); ++i) {
      const auto& r = j["roles"][i];
      const std::string path = "roles[" + std::to_string(i) + "]";
      if (!r.is_string() || !valid_name(r.get<std::string>())) {
        return Reply::fail(Problem::invalid("a role name is 1-64 characters: a letter, then letters, digits, '-', '_' or '.'", path));
      }
      if (std::find(roles.begin(), roles.end(), r.get<std::string>()) != roles.end()) {
        return Reply::fail(Problem::invalid("role '" + r.get<std::string>() + "' appears twice", path));
      }
      roles.push_back(r.get<std::string>());
    }
  }
  std::optional<Problem> ip;
  auto idem = idempotency_of(c, &ip);
  if (ip) return Reply::fail(*ip);
  if (idem) {
    if (auto r = replay(idem->key, idem->fingerprint)) return *r;
  }
  auto v = store_.create_verb(j["name"].get<std::string>(), roles, idem);
  if (!v) {
    if (v.error().code == storage::StoreCode::kReplay && idem) {
      if (auto r = replay(idem->key, idem->fingerprint)) return *r;
    }
    return Reply::fail(Problem::from_store(v.error()));
  }
  Reply r = Reply::json(201, verb_json(*v));
  r.headers.emplace_back("Location", "/v1/verbs/" + v->name);
  return r;
}

std::optional<Reply> Api::replay(const std::string& key, const std::string& fingerprint) {
  auto rec = store_.find_idempotency(key);
  if (!rec) return Reply::fail(Problem::from_store(rec.error()));
  if (!rec->has_value()) return std::nullopt;
  const auto& r = **rec;
  if (r.fingerprint != fingerprint) {
    return Reply::fail({422, "idempotency-key-reused",
                        "this Idempotency-Key was used for a different request; use a new key", "Idempotency-Key"});
  }
  Reply out;
  if (r.kind == "verb" && !r.ids.empty()) {
    auto v = store_.get_verb_by_id(r.ids.front());
    if (!v) return Reply::fail(Problem::from_store(v.error()));
    out = Reply::json(201, verb_json(*v));
  } else if (r.kind == "demonstration" && !r.ids.empty()) {
    auto d = store_.get_demonstration(r.ids.front(), false);
    if (!d) return Reply::fail(Problem::from_store(d.error()));
    out = Reply::json(201, demo_json(*d));
  } else if ((r.kind == "execution" || r.kind == "episode") && !r.ids.empty()) {
    auto e = store_.get_execution(r.ids.front());
    if (!e) return Reply::fail(Problem::from_store(e.error()));
    out = Reply::json(202, executions_.describe(*e));  // as it is now: a retry sees the job's progress
    out.headers.emplace_back("Location", "/v1/executions/" + std::to_string(e->id));
  } else if (r.kind == "scenarios" && !r.ids.empty()) {
    auto s = store_.get_scenario_set(r.ids.front(), true);
    if (!s) return Reply::fail(Problem::from_store(s.error()));
    out = Reply::json(201, scenario_set_reply(*s));
    out.headers.emplace_back("Location", "/v1/scenarios/" + std::to_string(s->id));
  } else {
    out = Reply::json(201, {{"imported", r.ids.size()}, {"demonstrations", r.ids}});
  }
  out.headers.emplace_back("Idempotency-Replayed", "true");
  return out;
}

Reply Api::list_verbs(const Call&) {
  auto vs = store_.list_verbs();
  if (!vs) return Reply::fail(Problem::from_store(vs.error()));
  json items = json::array();
  for (const auto& v : *vs) items.push_back(verb_json(v));
  return Reply::json(200, {{"verbs", items}});
}

Reply Api::get_verb(const Call& c) {
  auto v = store_.get_verb(c.req.matches[1]);
  if (!v) return Reply::fail(Problem::from_store(v.error()));
  return Reply::json(200, verb_json(*v));
}

Reply Api::delete_verb(const Call& c) {
  auto d = store_.delete_verb(c.req.matches[1]);
  if (!d) return Reply::fail(Problem::from_store(d.error()));
  Reply r;
  r.status = 204;
  return r;
}

Reply Api::get_model(const Call& c) {
  const std::string kind = c.req.has_param("kind") ? c.req.get_param_value("kind") : "signature";
  if (kind == "vfsm") return vfsm_model(c, c.req.matches[1]);
  if (c.req.has_param("format") && c.req.get_param_value("format") != "json") {
    return Reply::fail(Problem::invalid("kind=signature is only available as format=json", "format"));
  }
  if (kind != "signature") {
    return Reply::fail(Problem::invalid("unknown model kind '" + kind + "'; available: signature, vfsm", "kind"));
  }
  auto m = store_.get_model(c.req.matches[1], kind);
  if (!m) return Reply::fail(Problem::from_store(m.error()));
  return Reply::json(200, {{"verb", m->verb}, {"kind", m->kind}, {"version", m->version},
                           {"trained_on", m->trained_on}, {"updated_at", m->updated_at},
                           {"model", json::parse(m->body, nullptr, false)}});
}

Reply Api::list_model_versions(const Call& c) {
  const std::string kind = c.req.has_param("kind") ? c.req.get_param_value("kind") : "signature";
  if (kind != "signature" && kind != "vfsm-positive" && kind != "vfsm-negative") {
    return Reply::fail(Problem::invalid("unknown model kind '" + kind +
                                            "'; available: signature, vfsm-positive, vfsm-negative",
                                        "kind"));
  }
  auto versions = store_.list_model_versions(c.req.matches[1], kind);
  if (!versions) return Reply::fail(Problem::from_store(versions.error()));
  json list = json::array();
  for (const auto& v : *versions) {
    list.push_back({{"version", v.version}, {"trained_on", v.trained_on}, {"created_at", v.created_at}});
  }
  return Reply::json(200, {{"verb", std::string(c.req.matches[1])}, {"kind", kind}, {"versions", std::move(list)}});
}

// ---------------------------------------------------------------- demonstrations

namespace {

// Turns an NDJSON upload into the equivalent JSON body: the first line is
// the header {source, label, binding, scenario, format, length?, objects?};
// each later line is one element of the trace (a state for "states", a
// fluent object for "fluents", a frame — one state per object — for
// "tracks", whose header carries the "objects").
Parsed ndjson_to_body(const std::string& text) {
  json header;
  json elements = json::array();
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    auto nl = text.find('\n', pos);
    if (nl == std::string::npos) nl = text.size();
    std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    auto p = parse_json(line, "line " + std::to_string(line_no));
    if (p.problem) return p;
    if (header.is_null()) {
      if (!p.value.is_object()) return {json(), Problem::invalid("the first NDJSON line must be the header object", "line 1")};
      header = std::move(p.value);
    } else {
      elements.push_back(std::move(p.value));
    }
  }
  if (header.is_null()) return {json(), Problem::bad_request("the NDJSON body is empty")};
  if (!header.contains("format") || !header["format"].is_string()) {
    return {json(), Problem::invalid("the header line needs \"format\": \"states\", \"fluents\" or \"tracks\"", "format")};
  }
  json trace = json::object();
  if (header["format"] == "tracks") {
    if (!header.contains("objects")) {
      return {json(), Problem::invalid("a tracks upload's header line needs \"objects\" (the frames' objects, in order)",
                                       "objects")};
    }
    trace["tracks"] = {{"objects", std::move(header["objects"])}, {"frames", std::move(elements)}};
    header.erase("objects");
  } else {
    trace[header["format"].get<std::string>()] = std::move(elements);
  }
  if (header.contains("length")) trace["length"] = header["length"];
  header.erase("format");
  header.erase("length");
  header["trace"] = std::move(trace);
  return {std::move(header), std::nullopt};
}

}  // namespace

Reply Api::create_demonstration(const Call& c) {
  const auto type = media_type(c.req);
  Parsed p;
  if (type == "application/x-ndjson") {
    p = ndjson_to_body(c.body);
  } else if (is_json_type(type)) {
    p = parse_json(c.body);
  } else {
    return Reply::fail({415, "unsupported-media-type", "send application/json or application/x-ndjson", "Content-Type"});
  }
  if (p.problem) return Reply::fail(*p.problem);
  const json& j = p.value;
  if (auto e = expect_object(j, "")) return Reply::fail(*e);
  if (auto e = only_members(j, {"source", "label", "binding", "trace", "scenario"}, "")) return Reply::fail(*e);

  storage::NewDemonstration demo;
  std::optional<std::string> s;
  if (auto e = opt_string(j, "source", &s)) return Reply::fail(*e);
  if (s) {
    auto src = storage::parse_source(*s);
    if (!src) return Reply::fail(Problem::invalid("source must be teacher or robot", "source"));
    demo.source = *src;
  }
  s.reset();
  if (auto e = opt_string(j, "label", &s)) return Reply::fail(*e);
  if (s) {
    demo.label = storage::parse_label(*s);
    if (!demo.label) return Reply::fail(Problem::invalid("label must be success, violation, neither or null", "label"));
  }
  if (auto e = opt_string(j, "scenario", &demo.scenario, 256)) return Reply::fail(*e);
  if (j.contains("binding") && !j["binding"].is_null()) {
    if (auto e = parse_binding(j["binding"], "binding", &demo.binding)) return Reply::fail(*e);
  }
  if (!j.contains("trace")) return Reply::fail(Problem::invalid("missing member", "trace"));
  auto t = codecs_.decode(j["trace"], "trace");
  if (!t.ok()) return Reply::fail(t.problem);
  demo.trace_format = t.value->format;
  demo.relational = std::move(t.value->relational);
  demo.trace_json = dump(j["trace"]);

  std::optional<Problem> ip;
  auto idem = idempotency_of(c, &ip);
  if (ip) return Reply::fail(*ip);
  if (idem) {
    if (auto r = replay(idem->key, idem->fingerprint)) return *r;
  }
  auto d = store_.add_demonstration(c.req.matches[1], demo, idem);
  if (!d) {
    if (d.error().code == storage::StoreCode::kReplay && idem) {
      if (auto r = replay(idem->key, idem->fingerprint)) return *r;
    }
    return Reply::fail(Problem::from_store(d.error()));
  }
  Reply r = Reply::json(201, demo_json(*d));
  r.headers.emplace_back("Location", "/v1/demonstrations/" + std::to_string(d->id));
  return r;
}

Reply Api::import_lisp(const Call& c) {
  const auto type = media_type(c.req);
  if (type == "application/json" || type == "application/x-ndjson") {
    return Reply::fail({415, "unsupported-media-type", "send the Lisp fluent file as text/plain", "Content-Type"});
  }
  const std::string verb = c.req.matches[1];
  const std::string label_text = c.req.has_param("label") ? c.req.get_param_value("label") : "success";
  const auto label = storage::parse_label(label_text);
  if (!label) return Reply::fail(Problem::invalid("label must be success, violation or neither", "label"));
  const std::string source_text = c.req.has_param("source") ? c.req.get_param_value("source") : "teacher";
  const auto source = storage::parse_source(source_text);
  if (!source) return Reply::fail(Problem::invalid("source must be teacher or robot", "source"));
  RoleBinding binding;
  if (c.req.has_param("binding")) {
    // binding=role:object,role:object
    json b = json::object();
    const std::string text = c.req.get_param_value("binding");
    std::size_t start = 0;
    while (start < text.size()) {
      auto comma = text.find(',', start);
      if (comma == std::string::npos) comma = text.size();
      const std::string part = text.substr(start, comma - start);
      const auto colon = part.find(':');
      if (colon == std::string::npos) return Reply::fail(Problem::invalid("expected role:object[,role:object…]", "binding"));
      b[part.substr(0, colon)] = part.substr(colon + 1);
      start = comma + 1;
    }
    if (auto e = parse_binding(b, "binding", &binding)) return Reply::fail(*e);
  }
  if (c.body.empty()) return Reply::fail(Problem::bad_request("the body is empty; send a Kerr Lisp fluent file"));
  SymbolTable symbols;
  auto episodes = parse_kerr_text(c.body, verb + ".lisp", verb, symbols);
  if (!episodes) return Reply::fail(Problem{422, "invalid-lisp", episodes.error().describe(), "body"});
  if (episodes->empty()) return Reply::fail(Problem::invalid("the file holds no episode", "body"));
  std::vector<storage::NewDemonstration> demos;
  demos.reserve(episodes->size());
  for (std::size_t i = 0; i < episodes->size(); ++i) {
    const auto& e = (*episodes)[i];
    storage::NewDemonstration d;
    d.source = *source;
    d.label = *label;
    d.binding = binding;
    d.trace_format = "fluents";
    d.scenario = "kerr:" + verb + "#" + e.id;
    json fl = json::array();
    for (const auto& f : e.fluents) fl.push_back({{"p", symbols.name(f.prop)}, {"start", f.start}, {"end", f.end}});
    const json trace{{"fluents", std::move(fl)}, {"length", e.length}};
    auto t = codecs_.decode(trace, "episodes[" + std::to_string(i) + "]");
    if (!t.ok()) return Reply::fail(t.problem);
    d.relational = std::move(t.value->relational);
    d.trace_json = dump(trace);
    demos.push_back(std::move(d));
  }
  std::optional<Problem> ip;
  auto idem = idempotency_of(c, &ip);
  if (ip) return Reply::fail(*ip);
  if (idem) {
    if (auto r = replay(idem->key, idem->fingerprint)) return *r;
  }
  auto ids = store_.add_demonstrations(verb, demos, idem);
  if (!ids) {
    if (ids.error().code == storage::StoreCode::kReplay && idem) {
      if (auto r = replay(idem->key, idem->fingerprint)) return *r;
    }
    return Reply::fail(Problem::from_store(ids.error()));
  }
  return Reply::json(201, {{"verb", verb}, {"imported", ids->size()}, {"demonstrations", *ids}});
}

Reply Api::list_demonstrations(const Call& c) {
  storage::Page page;
  if (auto e = parse_page(c.req, &page)) return Reply::fail(*e);
  auto r = store_.list_demonstrations(c.req.matches[1], page);
  if (!r) return Reply::fail(Problem::from_store(r.error()));
  json items = json::array();
  for (const auto& d : r->items) items.push_back(demo_json(d));
  json out{{"demonstrations", items}};
  out["next_page_token"] = page_token(r->next_after_id);
  return Reply::json(200, out);
}

Reply Api::get_demonstration(const Call& c) {
  auto id = parse_id(c.req.matches[1]);
  if (!id) return Reply::fail(Problem::not_found("demonstration ids are positive integers", "id"));
  auto d = store_.get_demonstration(*id, true);
  if (!d) return Reply::fail(Problem::from_store(d.error()));
  return Reply::json(200, demo_json(*d));
}

Reply Api::delete_demonstration(const Call& c) {
  auto id = parse_id(c.req.matches[1]);
  if (!id) return Reply::fail(Problem::not_found("demonstration ids are positive integers", "id"));
  auto d = store_.delete_demonstration(*id);
  if (!d) return Reply::fail(Problem::from_store(d.error()));
  Reply r;
  r.status = 204;
  return r;
}

Reply Api::set_label(const Call& c) {
  auto id = parse_id(c.req.matches[1]);
  if (!id) return Reply::fail(Problem::not_found("demonstration ids are positive integers", "id"));
  if (c.req.has_param("auto")) {
    const std::string a = c.req.get_param_value("auto");
    if (a != "true" && a != "false") return Reply::fail(Problem::invalid("auto must be true or false", "auto"));
    if (a == "true") return auto_label(c, *id);
  }
  auto p = parse_json(c.body);
  if (p.problem) return Reply::fail(*p.problem);
  const json& j = p.value;
  if (auto e = expect_object(j, "")) return Reply::fail(*e);
  if (auto e = only_members(j, {"label"}, "")) return Reply::fail(*e);
  if (!j.contains("label")) return Reply::fail(Problem::invalid("missing member (null clears the label)", "label"));
  std::optional<storage::Label> label;
  if (!j["label"].is_null()) {
    if (!j["label"].is_string() || !(label = storage::parse_label(j["label"].get<std::string>()))) {
      return Reply::fail(Problem::invalid("label must be success, violation, neither or null", "label"));
    }
  }
  auto d = store_.set_label(*id, label);
  if (!d) return Reply::fail(Problem::from_store(d.error()));
  return Reply::json(200, demo_json(*d));
}

// PUT /v1/demonstrations/{id}/label?auto=true: the server's validator of
// the verb (core/sim/validators.h) labels the stored trace under its
// binding. The validators read only the order of Collision events, which
// the stored (collapsed) relational form keeps, so the label is the one
// the validator gives the trace as uploaded or executed.
Reply Api::auto_label(const Call& c, std::int64_t id) {
  if (!c.body.empty()) {
    auto p = parse_json(c.body);
    if (p.problem) return Reply::fail(*p.problem);
    if (!p.value.is_object() || !p.value.empty()) {
      return Reply::fail(Problem::invalid("with auto=true the validator chooses the label: send no body (or {})", "label"));
    }
  }
  auto d = store_.get_demonstration(id, true);
  if (!d) return Reply::fail(Problem::from_store(d.error()));
  const sim::VerbInfo* info = sim::find_verb(d->verb);
  if (!info) {
    return Reply::fail(Problem{422, "no-validator",
                               "verb '" + d->verb + "' has no validator (WW2D validates go, go_via, follow, intercept, "
                               "avoid and meet): give the label yourself",
                               "auto"});
  }
  SymbolTable symbols;
  const Pmts trace = storage::pmts_of(*d->relational, symbols);
  auto verdict = sim::validate(d->verb, trace, symbols, d->binding);
  if (!verdict) {
    return Reply::fail(Problem{422, "cannot-validate",
                               "the validator of '" + d->verb + "' cannot judge demonstration " + std::to_string(id) +
                                   ": " + verdict.error().message + " (its binding must name every role: " +
                                   roles_list(info->roles) + ")",
                               "binding"});
  }
  const auto label = storage::parse_label(sim::label_name(verdict->label));
  auto labelled = store_.set_label(id, label);
  if (!labelled) return Reply::fail(Problem::from_store(labelled.error()));
  json out = demo_json(*labelled);
  out["labelled_by"] = "validator";
  return Reply::json(200, out);
}

// ---------------------------------------------------------------- classify

Reply Api::classify(const Call& c) {
  if (!is_json_type(media_type(c.req))) {
    return Reply::fail({415, "unsupported-media-type", "send the query as application/json", "Content-Type"});
  }
  auto p = parse_json(c.body);
  if (p.problem) return Reply::fail(*p.problem);
  const json& j = p.value;
  if (auto e = expect_object(j, "")) return Reply::fail(*e);
  if (auto e = only_members(j, {"trace", "verbs", "method", "binding", "k"}, "")) return Reply::fail(*e);
  std::optional<std::string> method;
  if (auto e = opt_string(j, "method", &method)) return Reply::fail(*e);
  if (method && *method != "signature" && *method != "knn") {
    return Reply::fail(Problem::invalid("method must be signature or knn", "method"));
  }
  std::int32_t k = KnnOptions{}.k;
  if (j.contains("k")) {
    if (!j["k"].is_number_integer() || j["k"].get<std::int64_t>() < 1 || j["k"].get<std::int64_t>() > 1000) {
      return Reply::fail(Problem::invalid("k must be an integer in [1, 1000]", "k"));
    }
    k = j["k"].get<std::int32_t>();
  }
  std::vector<std::string> verbs;
  if (j.contains("verbs") && !j["verbs"].is_null()) {
    if (!j["verbs"].is_array()) return Reply::fail(Problem::invalid(std::string("expected an array of verb names, got ") + j["verbs"].type_name(), "verbs"));
    for (std::size_t i = 0; i < j["verbs"].size(); ++i) {
      if (!j["verbs"][i].is_string()) return Reply::fail(Problem::invalid("expected a verb name", "verbs[" + std::to_string(i) + "]"));
      verbs.push_back(j["verbs"][i].get<std::string>());
    }
  }
  RoleBinding binding;
  if (j.contains("binding") && !j["binding"].is_null()) {
    if (auto e = parse_binding(j["binding"], "binding", &binding)) return Reply::fail(*e);
  }
  if (!j.contains("trace")) return Reply::fail(Problem::invalid("missing member", "trace"));
  auto t = codecs_.decode(j["trace"], "trace");
  if (!t.ok()) return Reply::fail(t.problem);
  const auto query = storage::lift(t.value->relational, binding);
  auto out = classifier_.classify(query, verbs, method.value_or("signature"), k);
  if (!out.value) return Reply::fail(out.problem);
  json ranking = json::array();
  for (const auto& r : out.value->ranking) {
    json e{{"verb", r.verb}, {"distance", r.distance}};
    if (r.votes) e["votes"] = *r.votes;
    if (r.model_version > 0) e["model_version"] = r.model_version;
    ranking.push_back(std::move(e));
  }
  return Reply::json(200, {{"method", out.value->method}, {"sequence_length", out.value->sequence_length},
                           {"ranking", std::move(ranking)}});
}

// ---------------------------------------------------------------- recognition

namespace input {

// The optional `verbs` (array of names) and `binding` members of a request.
std::optional<Problem> verbs_and_binding(const json& j, std::vector<std::string>* verbs, RoleBinding* binding) {
  if (j.contains("verbs") && !j["verbs"].is_null()) {
    if (!j["verbs"].is_array()) {
      return Problem::invalid(std::string("expected an array of verb names, got ") + j["verbs"].type_name(), "verbs");
    }
    if (j["verbs"].size() > 1000) return Problem::invalid("at most 1000 verbs", "verbs");
    for (std::size_t i = 0; i < j["verbs"].size(); ++i) {
      if (!j["verbs"][i].is_string()) return Problem::invalid("expected a verb name", "verbs[" + std::to_string(i) + "]");
      verbs->push_back(j["verbs"][i].get<std::string>());
    }
  }
  if (j.contains("binding") && !j["binding"].is_null()) {
    if (auto e = parse_binding(j["binding"], "binding", binding)) return e;
  }
  return std::nullopt;
}

std::optional<Problem> json_body(const Call& c, json* out) {
  if (!is_json_type(media_type(c.req))) {
    return Problem{415, "unsupported-media-type", "send the body as application/json", "Content-Type"};
  }
  auto p = parse_json(c.body);
  if (p.problem) return p.problem;
  if (auto e = expect_object(p.value, "")) return e;
  *out = std::move(p.value);
  return std::nullopt;
}

}  // namespace input

Reply Api::vfsm_model(const Call& c, const std::string& verb) {
  const std::string format = c.req.has_param("format") ? c.req.get_param_value("format") : "json";
  if (format != "json" && format != "dot" && format != "svg") {
    return Reply::fail(Problem::invalid("format must be json, dot or svg", "format"));
  }
  auto pos = store_.get_model(verb, "vfsm-positive");
  if (!pos) {
    Problem p = Problem::from_store(pos.error());
    if (p.status == 404 && pos.error().where == "kind") {
      p.detail = "verb '" + verb + "' has no Verb FSM yet: upload a demonstration labelled success or violation";
    }
    return Reply::fail(p);
  }
  auto neg = store_.get_model(verb, "vfsm-negative");
  if (!neg && neg.error().code != storage::StoreCode::kNotFound) return Reply::fail(Problem::from_store(neg.error()));
  auto part = [](const storage::Model& m) {
    json body = json::parse(m.body, nullptr, false);
    json j{{"version", m.version}, {"trained_on", m.trained_on}, {"updated_at", m.updated_at}};
    if (body.is_object()) {
      for (const char* k : {"learner", "fraction", "fraction_used", "note", "traces", "machine"}) {
        if (body.contains(k)) j[k] = body[k];
      }
    }
    return j;
  };
  const std::int64_t version = pos->version + (neg ? neg->version : 0);
  if (format == "json") {
    json negative = neg ? part(*neg) : json{{"version", 0}, {"trained_on", json::array()}, {"machine", Vfsm().to_json(SymbolTable())}};
    return Reply::json(200, {{"verb", verb}, {"kind", "vfsm"}, {"version", version}, {"positive", part(*pos)},
                             {"negative", std::move(negative)}});
  }
  SymbolTable symbols;
  auto machine = [&](const storage::Model& m) -> std::optional<Vfsm> {
    auto body = json::parse(m.body, nullptr, false);
    if (!body.is_object() || !body.contains("machine")) return std::nullopt;
    auto v = Vfsm::from_json(body["machine"], symbols);
    if (!v) return std::nullopt;
    return std::move(v).value();
  };
  auto p = machine(*pos);
  std::optional<Vfsm> n = neg ? machine(*neg) : std::optional<Vfsm>(Vfsm());
  if (!p || !n) return Reply::fail(Problem{500, "internal", "the stored Verb FSM of '" + verb + "' cannot be read", ""});
  const std::string dot = vfsm_pair_dot(verb, *p, *n, symbols);
  Reply r;
  r.headers.emplace_back("X-Model-Version", std::to_string(version));
  if (format == "dot") {
    r.body = dot;
    r.content_type = "text/vnd.graphviz; charset=utf-8";
    return r;
  }
  Problem problem;
  auto svg = render_svg(dot, options_.graphviz_timeout, &problem);
  if (!svg) {
    Reply f = Reply::fail(problem);
    if (problem.status == 503) f.headers.emplace_back("Retry-After", "5");
    return f;
  }
  r.body = std::move(*svg);
  r.content_type = "image/svg+xml";
  return r;
}

// ---------------------------------------------------------------- operations

Reply Api::livez(const Call&) { return Reply::json(200, {{"status", "alive"}}); }

Reply Api::readyz(const Call&) {
  if (draining()) return Reply::fail({503, "draining", "the server is shutting down", ""});
  auto ping = store_.ping();
  if (!ping) return Reply::fail({503, "store-unavailable", "the store is not reachable: " + ping.error().message, ""});
  return Reply::json(200, {{"status", "ready"}});
}

Reply Api::metrics_text(const Call&) {
  std::string out;
  metrics_.render(out);
  auto gauge = [&out](const char* name, const char* help, double v) {
    out += std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " gauge\n" + name + " ";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    out += buf;
    out += "\n";
  };
  if (auto s = store_.stats()) {
    gauge("verbd_verbs", "Verbs stored.", static_cast<double>(s->verbs));
    gauge("verbd_demonstrations", "Demonstrations stored.", static_cast<double>(s->demonstrations));
    gauge("verbd_models", "Learned models stored.", static_cast<double>(s->models));
    gauge("verbd_schema_version", "Schema version of the database file.", s->schema_version);
    gauge("verbd_scenario_sets", "Scenario sets stored.", static_cast<double>(s->scenario_sets));
    out += "# HELP verbd_executions Execution jobs stored, by status.\n# TYPE verbd_executions gauge\n";
    for (const auto& [status, n] : s->executions) {
      out += "verbd_executions{status=\"" + std::string(storage::job_status_name(status)) + "\"} " + std::to_string(n) + "\n";
    }
  }
  gauge("verbd_execution_queue_length", "Execution jobs waiting for a worker.", static_cast<double>(executions_.queued()));
  gauge("verbd_execution_queue_capacity", "Execution jobs that may wait (--execution-queue).",
        static_cast<double>(executions_.options().queue_capacity));
  gauge("verbd_execution_workers", "Simulator worker threads (--workers).", executions_.options().workers);
  gauge("verbd_executions_running", "Execution jobs running now.", executions_.running());
  gauge("verbd_ready", "1 when the server accepts traffic, 0 while draining.", draining() ? 0 : 1);
  gauge("verbd_store_generation", "Committed changes to demonstrations or models since start.",
        static_cast<double>(store_.generation()));
  gauge("verbd_resident_memory_bytes", "Resident set size of the process.", static_cast<double>(resident_bytes()));
  Reply r;
  r.body = std::move(out);
  r.content_type = "text/plain; version=0.0.4";
  return r;
}

Reply Api::openapi_doc(const Call&) { return Reply::json(200, openapi_); }

}  // namespace verbd::api
