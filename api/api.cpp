// The router and middleware of the Api: the route table, and install(),
// which puts every request through request ids, authentication, body
// limits, problem documents for bare errors, the exception handler and the
// request log before and after its route handler. The handlers live in one
// file per resource (*_routes.cpp); the recognition and stream routes at the
// end of this file are on their way to theirs.
#include "api/api.h"

#include <httplib.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <regex>

#include "api/ids.h"
#include "api/input.h"
#include "api/sse.h"
#include "api/ui_routes.h"
#include "core/qual/utf8.h"

namespace verbd::api {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

// What the pre-routing handler learns about a request, for the handlers and
// the logger that run later on the same server thread.
struct RequestContext {
  bool active = false;
  std::string id;
  std::string route = "unmatched";
  Clock::time_point start;
  // Whose per-client quotas the request counts against: its API key (a hash
  // prefix, never the secret), or its remote address when keys are off.
  std::string client;
  // The memory budget its body holds (reserved before the body is read,
  // given back by the logger once the response is written).
  std::optional<MemoryBudget::Reservation> held;
};
thread_local RequestContext tl_request;

// The answer when a body's memory estimate does not fit the budget: 413 when
// it would not fit even alone, else 503 with Retry-After (set on `res`).
Problem memory_refusal(const MemoryBudget& budget, std::size_t need, httplib::Response& res) {
  if (need > budget.capacity()) {
    return Problem{413, "memory-budget", "this request would hold about " + std::to_string(need) + " bytes (" +
                   std::to_string(kBodyMemoryFactor) + " x its body), more than the server's whole memory budget of " +
                   std::to_string(budget.capacity()) + " bytes (--memory-budget)", "body"};
  }
  res.set_header("Retry-After", "1");
  return Problem{503, "memory-budget", "the requests in flight hold the server's memory budget (--memory-budget, " +
                 std::to_string(budget.capacity()) + " bytes); this one needs about " + std::to_string(need) +
                 ": retry shortly", ""};
}

// A chunked body's reservation grows in steps of this many body bytes, so a
// large upload takes the budget's atomic a few hundred times, not per chunk.
constexpr std::size_t kChunkedReserveStep = std::size_t{64} << 10;

// A 400 problem when the body, a path segment or a query parameter is not
// valid UTF-8 (every body verbd takes is text: JSON, NDJSON, YAML, Lisp).
std::optional<Problem> invalid_text(const httplib::Request& req, const std::string& body) {
  auto bad = [](const std::string& what, std::size_t at) {
    return Problem{400, "invalid-utf8", what + " is not valid UTF-8 (byte " + std::to_string(at) + ")", ""};
  };
  for (std::size_t i = 1; i < req.matches.size(); ++i) {
    if (auto at = first_invalid_utf8(req.matches[i].str())) return bad("the path", *at);
  }
  for (const auto& [name, value] : req.params) {
    if (auto at = first_invalid_utf8(name)) return bad("a query parameter name", *at);
    if (auto at = first_invalid_utf8(value)) {
      auto p = bad("query parameter '" + name + "'", *at);
      p.field = name;
      return p;
    }
  }
  if (auto at = first_invalid_utf8(body)) {
    auto p = bad("the request body", *at);
    p.field = "body";
    return p;
  }
  return std::nullopt;
}

// A 400 problem when a query parameter is given more than once: every
// parameter verbd reads takes one value, and cpp-httplib hands on the first.
std::optional<Problem> repeated_parameter(const httplib::Request& req) {
  for (auto it = req.params.begin(); it != req.params.end(); ++it) {
    const auto next = std::next(it);
    if (next != req.params.end() && next->first == it->first) {
      return Problem::bad_request("query parameter '" + it->first + "' is given more than once; give it once",
                                  it->first);
    }
  }
  return std::nullopt;
}

// Whether cpp-httplib decodes the body's Content-Encoding: it decodes exactly
// "gzip", "deflate" and "br" (one header, one coding) and would hand on any
// other (zstd, "gzip, gzip", GZIP) undecoded, to be read as text.
bool decodable_content_encoding(const httplib::Request& req) {
  const auto n = req.get_header_value_count("Content-Encoding");
  if (n == 0) return true;
  if (n > 1) return false;
  const std::string v = req.get_header_value("Content-Encoding");
  return v.empty() || v == "identity" || v == "gzip" || v == "deflate" || v == "br";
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

}  // namespace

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
      trainer_(store, options_.training),
      executions_(store, options_.executions, &trainer_),
      openapi_(openapi_document()) {
  codecs_.set_limits(options_.trace_limits);
  codecs_.set_work_limits(options_.work_limits);
  using C = const Call&;
  add("POST", "/v1/verbs", [this](C c) { return create_verb(c); });
  add("GET", "/v1/verbs", [this](C c) { return list_verbs(c); });
  add("GET", "/v1/verbs/{verb}", [this](C c) { return get_verb(c); });
  add("DELETE", "/v1/verbs/{verb}", [this](C c) { return delete_verb(c); });
  add("GET", "/v1/verbs/{verb}/model", [this](C c) { return get_model(c); });
  add("GET", "/v1/verbs/{verb}/model/versions", [this](C c) { return list_model_versions(c); });
  add("GET", "/v1/verbs/{verb}/model/events", [this](C c) { return model_events(c); });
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

void Api::record_refusal(const Refusal& r) {
  metrics_.refused(r.reason);
  nlohmann::json record = {{"msg", "request refused"}, {"status", r.status}, {"reason", r.reason},
                           {"detail", r.detail}, {"remote", r.remote}, {"route", "transport"}};
  if (!r.request_id.empty()) record["request_id"] = r.request_id;
  if (!r.method.empty()) {
    record["method"] = r.method;
    record["path"] = r.path;
  }
  log(LogLevel::kWarn, std::move(record));
}

void Api::install(httplib::Server& server) {
  const std::size_t max_body = options_.max_body_bytes;
  // cpp-httplib's own bound, in step with the transport's (which refuses a
  // Content-Length past it before reading) and with the content reader below.
  server.set_payload_max_length(max_body);

  // The framing of a body (Content-Length well-formed and within
  // --max-body-bytes, none on methods without one, not both Content-Length
  // and Transfer-Encoding) was checked by the transport before this runs
  // (server/request_stream.h).
  server.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    auto& ctx = tl_request;
    ctx.held.reset();
    ctx.active = true;
    ctx.start = Clock::now();
    ctx.route = "unmatched";
    ctx.client = "addr:" + req.remote_addr;
    const auto given = req.get_header_value("X-Request-ID");
    ctx.id = valid_token(given, 128) ? given : random_hex_id();
    res.set_header("X-Request-ID", ctx.id);
    if (draining()) res.set_header("Connection", "close");

    auto reject = [&](const Problem& p) {
      // The body (if any) is left unread: the connection cannot be reused.
      res.set_header("Connection", "close");
      send_problem(res, p, req.path, ctx.id);
      return httplib::Server::HandlerResponse::Handled;
    };
    if (media_type(req).starts_with("multipart/")) {
      return reject(Problem{415, "unsupported-media-type", "multipart bodies are not accepted; send JSON", ""});
    }
    const bool open = req.path == "/livez" || req.path == "/readyz" || req.path == "/metrics" ||
                      req.path == "/v1/openapi.json" ||
                      ((req.method == "GET" || req.method == "HEAD") && is_ui_path(req.path));
    if (options_.keys.enabled() && !open) {
      const auto auth = req.get_header_value("Authorization");
      Access access = Access::kNone;
      // The scheme is case-insensitive (RFC 9110 §11.1): "bearer" is as good as "Bearer".
      if (auth.size() > 7 && auth[6] == ' ' &&
          std::equal(auth.begin(), auth.begin() + 6, "bearer", [](char a, char b) { return std::tolower(static_cast<unsigned char>(a)) == b; })) {
        access = options_.keys.check(auth.substr(7));
        if (access != Access::kNone) ctx.client = "key:" + sha256_hex(auth.substr(7)).substr(0, 16);
      }
      if (access == Access::kNone) {
        res.set_header("WWW-Authenticate", "Bearer realm=\"verbd\"");
        return reject(Problem{401, "unauthenticated",
                              auth.empty() ? "this server requires `Authorization: Bearer <key>`"
                                           : "the bearer key is not valid",
                              "Authorization"});
      }
      // classify and recognize are POSTs that read: they change nothing.
      const bool reads = req.method == "GET" || req.method == "HEAD" ||
                         (req.method == "POST" && (req.path == "/v1/classify" || req.path == "/v1/recognize"));
      if (access == Access::kRead && !reads) {
        return reject(Problem{403, "forbidden", "this key is read-only; writes need a write key", "Authorization"});
      }
    }
    // What handling the body will hold, reserved before its first byte is
    // read. A chunked body starts with nothing and grows its reservation
    // as it arrives (the content reader below): reserving --max-body-bytes
    // up front would refuse every chunked upload on a budget below 40 of them.
    const auto length = req.get_header_value<std::uint64_t>("Content-Length");
    const std::size_t need = static_cast<std::size_t>(length) * kBodyMemoryFactor;
    if (auto held = memory_.reserve(need)) {
      ctx.held.emplace(std::move(*held));
    } else {
      return reject(memory_refusal(memory_, need, res));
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
    ctx.held.reset();  // the response is written: the body's memory is given back
    ctx.active = false;
  });

  // The web UI (api/ui_routes.h): embedded static files, not API operations.
  auto ui = [](const httplib::Request& req, httplib::Response& res) {
    tl_request.route = "/ui/";
    serve_ui(req, res);
  };
  server.Get("/", ui);
  server.Get("/ui", ui);
  server.Get(R"(/ui/.*)", ui);

  const std::size_t limit = max_body;
  for (const auto& route : routes_) {
    const auto pattern = route_regex(route.path);
    const auto* r = &route;
    auto run = [this, r](const httplib::Request& req, httplib::Response& res, const std::string& body) {
      tl_request.route = r->path;
      // Text from outside is checked once, here, before any route reads it:
      // everything verbd stores or answers is JSON, whose writer throws on
      // invalid UTF-8.
      if (auto p = invalid_text(req, body)) {
        send_problem(res, *p, req.path, tl_request.id);
        return;
      }
      if (auto p = repeated_parameter(req)) {
        send_problem(res, *p, req.path, tl_request.id);
        return;
      }
      Reply reply = r->handler(Call{req, body, tl_request.id, tl_request.client});
      if (reply.raw) {
        for (const auto& [k, v] : reply.headers) res.set_header(k, v);
        reply.raw(res);
        return;
      }
      if (reply.problem) {
        send_problem(res, *reply.problem, req.path, tl_request.id);
        // Every 503 says when to come back (a full disk, a busy database, …).
        const auto retry = [](const auto& h) { return h.first == "Retry-After"; };
        if (reply.problem->status == 503 && std::none_of(reply.headers.begin(), reply.headers.end(), retry)) {
          res.set_header("Retry-After", "5");
        }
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
    auto h = [this, run, limit](const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& reader) {
      // Without Content-Length or Transfer-Encoding a request has no body
      // (RFC 9112 §6.3); cpp-httplib would read one until the connection
      // closed or timed out (`curl -X PUT` sends neither).
      if (!req.has_header("Content-Length") && !req.has_header("Transfer-Encoding")) {
        run(req, res, std::string());
        return;
      }
      if (!decodable_content_encoding(req)) {
        // Refused unread: the connection closes, so the body is never parsed.
        res.set_header("Connection", "close");
        send_problem(res, Problem{415, "unsupported-media-type",
                                  "unsupported Content-Encoding; send one of gzip, deflate, br or identity, "
                                  "in lower case, once",
                                  "Content-Encoding"},
                     req.path, tl_request.id);
        return;
      }
      std::string body;
      bool too_large = false;
      std::optional<Problem> over_budget;
      auto& held = tl_request.held;
      const bool ok = reader([&](const char* data, std::size_t n) {
        if (body.size() + n > limit) {
          too_large = true;
          return false;
        }
        // A chunked (or decompressed) body past what was reserved for it
        // reserves more before it is kept.
        const std::size_t need = (body.size() + n) * kBodyMemoryFactor;
        if (held && need > held->bytes()) {
          const std::size_t ahead = std::min(limit, body.size() + n + kChunkedReserveStep) * kBodyMemoryFactor;
          if (!held->grow_to(ahead) && !held->grow_to(need)) {
            over_budget = memory_refusal(memory_, need, res);
            return false;
          }
        }
        body.append(data, n);
        return true;
      });
      if (!ok) {
        res.set_header("Connection", "close");
        if (over_budget) {
          send_problem(res, *over_budget, req.path, tl_request.id);
        } else if (too_large) {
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

}  // namespace verbd::api
