// The demonstration routes: POST /v1/verbs/{verb}/demonstrations (JSON or
// NDJSON), POST /v1/verbs/{verb}:import (a Kerr Lisp fluent file), GET
// /v1/verbs/{verb}/demonstrations, GET/DELETE /v1/demonstrations/{id} and
// PUT /v1/demonstrations/{id}/label (given, or ?auto=true: the validator's).
#include <algorithm>
#include <string>
#include <vector>

#include <httplib.h>

#include "api/api.h"
#include "api/input.h"
#include "api/limits.h"
#include "api/trace_codec.h"
#include "api/views.h"
#include "core/qual/lisp_reader.h"
#include "core/sim/tracks.h"
#include "core/sim/validators.h"
#include "core/learn/training.h"
#include "core/qual/relational_trace.h"
#include "storage/codecs.h"

namespace verbd::api {

using namespace input;
using nlohmann::json;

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

// ?include=states: the relational form's states, one per step as recognition
// counts them (consecutive identical states collapsed, whatever the format
// the trace was uploaded in), and for a tracks trace each step's first frame
// ("step_frames"), so that a player of the frames can show the state and
// place recognition's steps. Refused past the largest body the server
// accepts (the states cost about as much to send).
std::size_t states_bytes(const RelationalTrace& r) {
  std::size_t bytes = 2 + 3 * static_cast<std::size_t>(std::max(r.length, 0));
  for (const auto& f : r.fluents) {
    bytes += static_cast<std::size_t>(std::max(f.end - f.start, 0)) * (f.prop.size() + 3);
  }
  return bytes;
}

// `trace` is the demonstration's trace as uploaded (demo_json's "trace").
json states_json(const storage::Demonstration& d, const json& trace) {
  SymbolTable symbols;
  const Pmts pmts = collapse(pmts_of(*d.relational, symbols));
  json states = json::array();
  for (const State& s : pmts) {
    json props = json::array();
    for (PropId p : s.props()) props.push_back(symbols.name(p));
    states.push_back(std::move(props));
  }
  json out{{"states", std::move(states)}};
  if (d.trace_format == "tracks" && trace.is_object() && trace.contains("tracks")) {
    // The frames' states again (the upload's extraction), collapsed the way
    // the stored form was; left out if they no longer agree (an older
    // extractor stored it).
    SymbolTable frame_symbols;
    std::vector<std::size_t> first;
    auto tracks = sim::tracks_from_json(trace["tracks"]);
    auto frames = tracks ? sim::states_from_tracks(*tracks, frame_symbols) : Result<Pmts>(tracks.error());
    if (frames) {
      const Pmts collapsed = collapse(*frames, &first);
      // The same propositions step by step (each table interns in its own order).
      auto names = [](const State& st, const SymbolTable& table) {
        std::vector<std::string> n;
        for (PropId p : st.props()) n.push_back(table.name(p));
        std::sort(n.begin(), n.end());
        return n;
      };
      bool same = collapsed.size() == pmts.size();
      for (std::size_t k = 0; same && k < pmts.size(); ++k) {
        same = names(collapsed[k], frame_symbols) == names(pmts[k], symbols);
      }
      if (same) out["step_frames"] = first;
    }
  }
  return out;
}

}  // namespace

Reply Api::create_demonstration(const Call& c) {
  std::optional<std::chrono::milliseconds> wait;
  if (auto e = parse_wait(c.req, &wait)) return Reply::fail(*e);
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
    demo.label = parse_label(*s);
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

  std::optional<storage::IdempotencyKey> idem;
  if (auto e = idempotency_of(c, &idem)) return Reply::fail(*e);
  if (auto r = replay(idem, wait)) return *r;
  auto d = store_.add_demonstration(c.req.matches[1], demo, idem);
  if (!d) return refused_create(d.error(), idem);
  json out = demo_json(*d);
  add_training(out, d->verb, d->change, wait);
  Reply r = Reply::json(201, out);
  r.headers.emplace_back("Location", "/v1/demonstrations/" + std::to_string(d->id));
  return r;
}

Reply Api::import_lisp(const Call& c) {
  const auto type = media_type(c.req);
  if (type == "application/json" || type == "application/x-ndjson") {
    return Reply::fail({415, "unsupported-media-type", "send the Lisp fluent file as text/plain", "Content-Type"});
  }
  const std::string verb = c.req.matches[1];
  std::optional<std::chrono::milliseconds> wait;
  if (auto e = parse_wait(c.req, &wait)) return Reply::fail(*e);
  const std::string label_text = c.req.has_param("label") ? c.req.get_param_value("label") : "success";
  const auto label = parse_label(label_text);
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
  std::optional<storage::IdempotencyKey> idem;
  if (auto e = idempotency_of(c, &idem)) return Reply::fail(*e);
  if (auto r = replay(idem, wait)) return *r;
  auto added = store_.add_demonstrations(verb, demos, idem);
  if (!added) return refused_create(added.error(), idem);
  json out{{"verb", verb}, {"imported", added->ids.size()}, {"demonstrations", added->ids}};
  add_training(out, verb, added->change, wait);
  return Reply::json(201, out);
}

Reply Api::list_demonstrations(const Call& c) {
  storage::Page page;
  if (auto e = parse_page(c.req, &page)) return Reply::fail(*e);
  storage::DemonstrationFilter filter;
  if (c.req.has_param("label")) {
    const std::string l = c.req.get_param_value("label");
    filter.unlabelled = l == "unlabelled";
    if (!filter.unlabelled && !(filter.label = parse_label(l))) {
      return Reply::fail(Problem::invalid("label must be success, violation, neither or unlabelled", "label"));
    }
  }
  if (c.req.has_param("source")) {
    if (!(filter.source = storage::parse_source(c.req.get_param_value("source")))) {
      return Reply::fail(Problem::invalid("source must be teacher or robot", "source"));
    }
  }
  auto r = store_.list_demonstrations(c.req.matches[1], page, filter);
  if (!r) return Reply::fail(problem_from(r.error()));
  json items = json::array();
  for (const auto& d : r->items) items.push_back(demo_json(d));
  json out{{"demonstrations", items}};
  out["next_page_token"] = page_token(r->next_after_id);
  return Reply::json(200, out);
}

Reply Api::get_demonstration(const Call& c) {
  auto id = parse_id(c.req.matches[1]);
  if (!id) return Reply::fail(Problem::not_found("demonstration ids are positive integers", "id"));
  bool with_states = false;
  if (c.req.has_param("include")) {
    if (c.req.get_param_value("include") != "states") {
      return Reply::fail(Problem::invalid("include must be states", "include"));
    }
    with_states = true;
  }
  auto d = store_.get_demonstration(*id, true);
  if (!d) return Reply::fail(problem_from(d.error()));
  json out = demo_json(*d);
  if (with_states) {
    const std::size_t bytes = states_bytes(*d->relational);
    if (bytes > options_.max_body_bytes) {
      return Reply::fail(too_much_work("the states of the answer, in bytes (estimated)", bytes,
                                       options_.max_body_bytes, "max-body-bytes", "include"));
    }
    // What building them holds is reserved like a body of their size.
    auto held = memory_.reserve(bytes * kBodyMemoryFactor);
    if (!held) {
      Reply r = Reply::fail(Problem{503, "memory-budget",
                                    "the requests in flight hold the server's memory budget (--memory-budget); "
                                    "the states of this demonstration need about " +
                                        std::to_string(bytes * kBodyMemoryFactor) + " bytes: retry shortly",
                                    "include"});
      r.headers.emplace_back("Retry-After", "1");
      return r;
    }
    out.update(states_json(*d, out.contains("trace") ? out["trace"] : json()));
  }
  return Reply::json(200, out);
}

Reply Api::delete_demonstration(const Call& c) {
  auto id = parse_id(c.req.matches[1]);
  if (!id) return Reply::fail(Problem::not_found("demonstration ids are positive integers", "id"));
  std::optional<std::chrono::milliseconds> wait;
  if (auto e = parse_wait(c.req, &wait)) return Reply::fail(*e);
  auto before = store_.get_demonstration(*id, false);  // its verb, for the training headers
  if (!before) return Reply::fail(problem_from(before.error()));
  auto change = store_.delete_demonstration(*id);
  if (!change) return Reply::fail(problem_from(change.error()));
  Reply r;
  r.status = 204;
  // No body on a 204: the "training" member's fields as headers.
  json out;
  add_training(out, before->verb, *change, wait);
  if (out.contains("training")) {
    const json& t = out["training"];
    r.headers.emplace_back("Training-Change", std::to_string(t["change"].get<std::int64_t>()));
    r.headers.emplace_back("Training-Trained-Through", std::to_string(t["trained_through"].get<std::int64_t>()));
    r.headers.emplace_back("Training-Pending", t["pending"].get<bool>() ? "true" : "false");
    if (t.contains("wait")) r.headers.emplace_back("Training-Wait", t["wait"].get<std::string>());
  }
  return r;
}

Reply Api::set_label(const Call& c) {
  auto id = parse_id(c.req.matches[1]);
  if (!id) return Reply::fail(Problem::not_found("demonstration ids are positive integers", "id"));
  std::optional<std::chrono::milliseconds> wait;
  if (auto e = parse_wait(c.req, &wait)) return Reply::fail(*e);
  if (c.req.has_param("auto")) {
    const std::string a = c.req.get_param_value("auto");
    if (a != "true" && a != "false") return Reply::fail(Problem::invalid("auto must be true or false", "auto"));
    if (a == "true") return auto_label(c, *id, wait);
  }
  auto p = parse_json(c.body);
  if (p.problem) return Reply::fail(*p.problem);
  const json& j = p.value;
  if (auto e = expect_object(j, "")) return Reply::fail(*e);
  if (auto e = only_members(j, {"label"}, "")) return Reply::fail(*e);
  if (!j.contains("label")) return Reply::fail(Problem::invalid("missing member (null clears the label)", "label"));
  std::optional<Label> label;
  if (!j["label"].is_null()) {
    if (!j["label"].is_string() || !(label = parse_label(j["label"].get<std::string>()))) {
      return Reply::fail(Problem::invalid("label must be success, violation, neither or null", "label"));
    }
  }
  auto d = store_.set_label(*id, label);
  if (!d) return Reply::fail(problem_from(d.error()));
  json out = demo_json(*d);
  add_training(out, d->verb, d->change, wait);
  return Reply::json(200, out);
}

// PUT /v1/demonstrations/{id}/label?auto=true: the server's validator of
// the verb (core/sim/validators.h) labels the stored trace under its
// binding. The validators read only the order of Collision events, which
// the stored (collapsed) relational form keeps, so the label is the one
// the validator gives the trace as uploaded or executed.
Reply Api::auto_label(const Call& c, std::int64_t id, std::optional<std::chrono::milliseconds> wait) {
  if (!c.body.empty()) {
    auto p = parse_json(c.body);
    if (p.problem) return Reply::fail(*p.problem);
    if (!p.value.is_object() || !p.value.empty()) {
      return Reply::fail(Problem::invalid("with auto=true the validator chooses the label: send no body (or {})", "label"));
    }
  }
  auto d = store_.get_demonstration(id, true);
  if (!d) return Reply::fail(problem_from(d.error()));
  const sim::VerbInfo* info = sim::find_verb(d->verb);
  if (!info) {
    return Reply::fail(Problem{422, "no-validator",
                               "verb '" + d->verb + "' has no validator (WW2D validates go, go_via, follow, intercept, "
                               "avoid and meet): give the label yourself",
                               "auto"});
  }
  SymbolTable symbols;
  const Pmts trace = pmts_of(*d->relational, symbols);
  auto verdict = sim::validate(d->verb, trace, symbols, d->binding);
  if (!verdict) {
    return Reply::fail(Problem{422, "cannot-validate",
                               "the validator of '" + d->verb + "' cannot judge demonstration " + std::to_string(id) +
                                   ": " + verdict.error().message + " (its binding must name every role: " +
                                   roles_list(info->roles) + ")",
                               "binding"});
  }
  auto labelled = store_.set_label(id, verdict->label);
  if (!labelled) return Reply::fail(problem_from(labelled.error()));
  json out = demo_json(*labelled);
  out["labelled_by"] = "validator";
  add_training(out, labelled->verb, labelled->change, wait);
  return Reply::json(200, out);
}

}  // namespace verbd::api
