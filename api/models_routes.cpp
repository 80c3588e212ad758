// The model routes: GET /v1/verbs/{verb}/model (the signature as JSON, or
// the Verb FSM pair as JSON, DOT or SVG with kind=vfsm; the JSON forms with
// the verb's training counters and a strong ETag, If-None-Match → 304),
// GET /v1/verbs/{verb}/model/versions (paged, oldest first, each version's
// diff to the one before) and GET /v1/verbs/{verb}/model/events (SSE: one
// model-ready event each time the verb's trained_through advances). The model's
// `excluded` lists the stored demonstrations over today's work limits,
// which train none of the verb's models (storage::Store::excluded_from_training).
#include <httplib.h>

#include "api/api.h"
#include "api/graphviz.h"
#include "api/input.h"
#include "api/sse.h"
#include "api/etag.h"

namespace verbd::api {

using namespace input;
using nlohmann::json;

namespace {

// render_svg's errors in Graphviz's words: each says what to ask for instead.
Problem svg_problem(const Error& e) {
  switch (e.code) {
    case ErrorCode::kNotFound: return {503, "graphviz-missing", e.message, e.where};
    case ErrorCode::kUnavailable: return {503, "graphviz-timeout", e.message, e.where};
    default: return {500, "internal", e.message, ""};
  }
}

// The verb's stored demonstrations over today's work limits, which train
// none of its models: [{"demonstration", "why"}] (empty when it cannot be read).
json excluded_json(storage::Store& store, const std::string& verb) {
  json out = json::array();
  auto excluded = store.excluded_from_training(verb);
  if (!excluded) return out;
  for (const auto& e : *excluded) out.push_back({{"demonstration", e.id}, {"why", e.why}});
  return out;
}

// The training members of a model answer: the change counter its models
// include, the verb's counter, and whether changes wait for a build. A build
// that runs with nothing new (a warm-up, a retry that lost a race) is not
// pending: it would change the answer, and so its ETag, for nothing.
void add_counters(json& out, std::int64_t trained_through, std::int64_t changes) {
  out["trained_through"] = trained_through;
  out["changes"] = changes;
  out["pending"] = changes > trained_through;
}

// A JSON model answer with a strong ETag from its body; 304 without a body
// when the client has it already.
Reply tagged(const httplib::Request& req, std::string body) {
  Reply r;
  r.body = std::move(body);
  const std::string etag = strong_etag(r.body);
  r.headers.emplace_back("ETag", etag);
  if (matches_etag(req, etag)) {
    r.status = 304;
    r.body.clear();
  }
  return r;
}

}  // namespace

Reply Api::get_model(const Call& c) {
  const std::string kind = c.req.has_param("kind") ? c.req.get_param_value("kind") : "signature";
  if (kind == "vfsm") return vfsm_model(c, c.req.matches[1]);
  if (c.req.has_param("format") && c.req.get_param_value("format") != "json") {
    return Reply::fail(Problem::invalid("kind=signature is only available as format=json", "format"));
  }
  if (kind != "signature") {
    return Reply::fail(Problem::invalid("unknown model kind '" + kind + "'; available: signature, vfsm", "kind"));
  }
  auto m = store_.get_model(c.req.matches[1], ModelKind::kSignature);
  if (!m) return Reply::fail(problem_from(m.error()));
  auto v = store_.find_verb(m->verb);
  if (!v) return Reply::fail(problem_from(v.error()));
  json out{{"verb", m->verb}, {"kind", model_kind_name(m->kind)}, {"version", m->version},
           {"trained_on", m->trained_on}, {"excluded", excluded_json(store_, m->verb)},
           {"updated_at", m->updated_at}};
  add_counters(out, m->trained_through, v->changes);
  // The stored body is spliced in as text: a signature of millions of
  // tokens would take several times its size as a document.
  std::string text = dump(out);
  text.pop_back();
  text += ",\"model\":";
  text += m->body;
  text += '}';
  return tagged(c.req, std::move(text));
}

Reply Api::list_model_versions(const Call& c) {
  const std::string kind = c.req.has_param("kind") ? c.req.get_param_value("kind") : "signature";
  const auto model_kind = parse_model_kind(kind);
  if (!model_kind) {
    return Reply::fail(Problem::invalid("unknown model kind '" + kind +
                                            "'; available: signature, vfsm-positive, vfsm-negative",
                                        "kind"));
  }
  storage::Page page;
  if (auto e = parse_page(c.req, &page)) return Reply::fail(*e);
  auto versions = store_.list_model_versions(c.req.matches[1], *model_kind, page);
  if (!versions) return Reply::fail(problem_from(versions.error()));
  json list = json::array();
  for (const auto& v : versions->items) {
    list.push_back({{"version", v.version}, {"added", v.added}, {"removed", v.removed}, {"count", v.count},
                    {"trained_through", v.trained_through}, {"created_at", v.created_at}});
  }
  return Reply::json(200, {{"verb", std::string(c.req.matches[1])}, {"kind", kind}, {"versions", std::move(list)},
                           {"next_page_token", page_token(versions->next_after_id)}});
}

Reply Api::vfsm_model(const Call& c, const std::string& verb) {
  const std::string format = c.req.has_param("format") ? c.req.get_param_value("format") : "json";
  if (format != "json" && format != "dot" && format != "svg") {
    return Reply::fail(Problem::invalid("format must be json, dot or svg", "format"));
  }
  auto pos = store_.get_model(verb, ModelKind::kVfsmPositive);
  if (!pos) {
    Problem p = problem_from(pos.error());
    if (p.status == 404 && pos.error().where == "kind") {
      p.detail = "verb '" + verb + "' has no Verb FSM yet: upload a demonstration labelled success or violation";
    }
    return Reply::fail(p);
  }
  auto neg = store_.get_model(verb, ModelKind::kVfsmNegative);
  if (!neg && neg.error().code != ErrorCode::kNotFound) return Reply::fail(problem_from(neg.error()));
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
    auto v = store_.find_verb(verb);
    if (!v) return Reply::fail(problem_from(v.error()));
    json out{{"verb", verb}, {"kind", "vfsm"}, {"version", version}, {"positive", part(*pos)},
             {"negative", std::move(negative)}, {"excluded", excluded_json(store_, verb)}};
    add_counters(out, pos->trained_through, v->changes);
    return tagged(c.req, dump(out));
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
  auto svg = render_svg(dot, options_.graphviz_timeout);
  if (!svg) {
    Reply f = Reply::fail(svg_problem(svg.error()));
    if (f.problem->status == 503) f.headers.emplace_back("Retry-After", "5");
    return f;
  }
  r.body = std::move(svg).value();
  r.content_type = "image/svg+xml";
  return r;
}

// GET /v1/verbs/{verb}/model/events: a model-ready event at once with the
// current state, then one each time the verb's trained_through advances
// (its id is that trained_through, so Last-Event-ID resumes after it). Ends
// when the verb is deleted or the server drains.
Reply Api::model_events(const Call& c) {
  const std::string verb = c.req.matches[1];
  std::int64_t after = 0;
  if (auto e = last_event_id(c.req, &after)) return Reply::fail(*e);
  if (!c.req.has_header("Last-Event-ID")) after = -1;  // the current state first, even at trained_through 0
  auto v = store_.find_verb(verb);
  if (!v) return Reply::fail(problem_from(v.error()));
  if (auto refused = event_connection_refused(streams_.acquire_connection(c.client),
                                              "poll GET /v1/verbs/" + verb + "/model")) {
    return *refused;
  }
  Reply r;
  r.raw = [this, verb, verb_id = v->id, after, client = c.client](httplib::Response& res) {
    auto source = [this, verb, verb_id](std::int64_t* cursor, bool* finished) -> std::string {
      const bool advanced =
          trainer_.wait(verb_id, *cursor + 1, std::chrono::steady_clock::now() + std::chrono::milliseconds(500));
      if (!advanced && *cursor >= 0) {
        if (trainer_.gone(verb_id)) *finished = true;  // deleted (DELETE /v1/verbs/{verb} tells the trainer)
        return "";
      }
      auto v = store_.get_verb_by_id(verb_id);
      if (!v && v.error().code != ErrorCode::kNotFound) return "";  // the store is busy: next time
      if (!v || v->name != verb) {
        *finished = true;  // the verb is gone
        return "";
      }
      auto now = training_now(*v);
      if (!now) return "";
      if (now->trained_through <= *cursor) return "";
      *cursor = now->trained_through;
      json versions = json::object();
      for (const auto& [kind, version] : now->versions) versions[model_kind_name(kind)] = version;
      return jobs::sse_text(now->trained_through, "model-ready",
                            {{"verb", verb}, {"trained_through", now->trained_through}, {"changes", now->changes},
                             {"pending", now->changes > now->trained_through},
                             {"versions", std::move(versions)}});
    };
    write_sse(res, after, source, [this] { return draining(); },
              [this, client] { streams_.release_connection(client); });
  };
  return r;
}

}  // namespace verbd::api
