// Live recognition: POST /v1/streams, GET and DELETE /v1/streams/{id},
// POST /v1/streams/{id}/states and GET /v1/streams/{id}/events (SSE). The
// registry and what its events mean: api/streams.h.
#include <httplib.h>

#include "api/api.h"
#include "api/input.h"
#include "api/sse.h"

namespace verbd::api {

using nlohmann::json;
using namespace input;

Reply Api::create_stream(const Call& c) {
  json j = json::object();
  if (!c.body.empty()) {  // an empty body: every verb, no binding
    if (auto e = json_body(c, &j)) return Reply::fail(*e);
  }
  if (auto e = only_members(j, {"verbs", "binding"}, "")) return Reply::fail(*e);
  std::vector<std::string> verbs;
  RoleBinding binding;
  if (auto e = verbs_and_binding(j, &verbs, &binding)) return Reply::fail(*e);
  auto snap = recognizers_.snapshot();
  if (!snap) return Reply::fail(problem_from(snap.error()));
  auto target = recognizers_.target(**snap, verbs, binding);
  if (!target) return Reply::fail(problem_from(target.error()));
  auto out = streams_.create(*snap, std::move(target).value(), c.client);
  if (!out) {
    const Error& e = out.error();
    if (e.code == ErrorCode::kUnavailable && e.where == "client") {
      Reply r = Reply::fail(Problem{429, "client-stream-share-taken", e.message, ""});
      r.headers.emplace_back("Retry-After", "5");
      return r;
    }
    if (e.code == ErrorCode::kUnavailable) {
      Reply r = Reply::fail(Problem{503, "too-many-streams", e.message, ""});
      r.headers.emplace_back("Retry-After", "5");
      return r;
    }
    return Reply::fail(problem_from(e));
  }
  Reply r = Reply::json(201, *out);
  r.headers.emplace_back("Location", "/v1/streams/" + (*out)["id"].get<std::string>());
  return r;
}

Reply Api::get_stream(const Call& c) {
  auto out = streams_.describe(c.req.matches[1]);
  if (!out) return Reply::fail(problem_from(out.error()));
  return Reply::json(200, *out);
}

Reply Api::delete_stream(const Call& c) {
  if (!streams_.close(c.req.matches[1])) {
    return Reply::fail(Problem::not_found("no open stream '" + std::string(c.req.matches[1]) + "'", "id"));
  }
  Reply r;
  r.status = 204;
  return r;
}

Reply Api::post_states(const Call& c) {
  json j;
  if (auto e = json_body(c, &j)) return Reply::fail(*e);
  if (auto e = only_members(j, {"states", "state"}, "")) return Reply::fail(*e);
  json states;
  if (j.contains("states") == j.contains("state")) {
    return Reply::fail(Problem::invalid("give either \"states\" (an array of states) or \"state\" (one state)", "states"));
  }
  if (j.contains("state")) states = json::array({j["state"]});
  else states = j["states"];
  if (!states.is_array() || states.empty()) {
    return Reply::fail(Problem::invalid("expected a non-empty array of states", j.contains("state") ? "state" : "states"));
  }
  if (states.size() > 100000) return Reply::fail(Problem::invalid("at most 100000 states per request", "states"));
  // Each state as given (streams are not collapsed: a step is a step).
  const std::string base = j.contains("state") ? "state" : "states";
  std::vector<std::vector<std::string>> steps;
  steps.reserve(states.size());
  for (std::size_t i = 0; i < states.size(); ++i) {
    const std::string sp = j.contains("state") ? base : base + "[" + std::to_string(i) + "]";
    const json& st = states[i];
    if (!st.is_array()) {
      return Reply::fail(Problem::invalid(std::string("expected a state (an array of propositions), got ") + st.type_name(), sp));
    }
    std::vector<std::string> props;
    props.reserve(st.size());
    for (std::size_t k = 0; k < st.size(); ++k) {
      if (auto e = check_proposition(st[k], sp + "[" + std::to_string(k) + "]", codecs_.limits())) return Reply::fail(*e);
      props.push_back(st[k].get<std::string>());
    }
    steps.push_back(std::move(props));
  }
  std::optional<Problem> refused;
  auto out = streams_.push(c.req.matches[1], steps, &refused);
  if (!out) return Reply::fail(refused ? *refused : problem_from(out.error()));
  return Reply::json(200, *out);
}

Reply Api::stream_events(const Call& c) {
  std::int64_t after = 0;
  if (auto e = last_event_id(c.req, &after)) return Reply::fail(*e);
  auto found = streams_.begin_events(c.req.matches[1]);
  if (!found) return Reply::fail(problem_from(found.error()));
  auto s = std::move(found).value();
  if (auto refused = event_connection_refused(streams_.acquire_connection(c.client),
                                              "POST states and read the events from the response")) {
    streams_.end_events(*s);
    return *refused;
  }
  Reply r;
  r.raw = [this, s, after, client = c.client](httplib::Response& res) {
    write_sse(
        res, after,
        [this, s](std::int64_t* cursor, bool* finished) {
          return streams_.next_events(*s, cursor, std::chrono::milliseconds(500), finished);
        },
        [this] { return draining(); },
        [this, s, client] {
          streams_.end_events(*s);
          streams_.release_connection(client);
        });
  };
  return r;
}

Reply Api::too_many_event_connections(const std::string& instead) const {
  Reply r = Reply::fail(Problem{503, "too-many-event-connections",
                                "at most " + std::to_string(streams_.options().max_event_connections) +
                                    " event connections may be open at once; retry later, or " + instead,
                                ""});
  r.headers.emplace_back("Retry-After", "5");
  return r;
}

std::optional<Reply> Api::event_connection_refused(Admission admission, const std::string& instead) const {
  switch (admission) {
    case Admission::kAdmitted: return std::nullopt;
    case Admission::kAllTaken: return too_many_event_connections(instead);
    case Admission::kClientShareTaken: break;
  }
  Reply r = Reply::fail(Problem{429, "client-event-share-taken",
                                "this client (API key, or address without keys) holds its share of the event "
                                "connections (--max-event-connections-per-client " +
                                    std::to_string(streams_.options().max_event_connections_per_client) +
                                    "); close one, retry later, or " + instead,
                                ""});
  r.headers.emplace_back("Retry-After", "5");
  return r;
}

}  // namespace verbd::api
