// The routes of scenarios and execution jobs (issue #6 §5): POST/GET
// /v1/scenarios, POST /v1/verbs/{verb}/executions, GET /v1/executions[/{id}],
// GET /v1/executions/{id}/events (SSE) and POST /v1/executions/{id}:cancel.
// Everything a job needs is checked here, at POST time, so that a queued
// job fails only when the store changed under it.
#include <httplib.h>

#include <algorithm>
#include <limits>

#include "api/api.h"
#include "api/input.h"
#include "api/sse.h"
#include "core/sim/scenario_yaml.h"

namespace verbd::api {

using namespace input;
using nlohmann::json;

namespace {

constexpr std::size_t kMaxScenarios = 10000;

bool is_yaml_type(const std::string& t) {
  return t == "application/yaml" || t == "text/yaml" || t == "application/x-yaml" || t == "text/x-yaml";
}

// A parse_scenarios_yaml error as a problem: "body: document 2: start[0].x"
// names scenarios[2].start[0].x; "body:3:7" is a syntax error at line 3.
Problem yaml_problem(const Error& e) {
  const std::string doc = "body: document ";
  if (e.where.rfind(doc, 0) == 0) {
    std::string rest = e.where.substr(doc.size());
    const auto colon = rest.find(": ");
    std::string field = "scenarios[" + rest.substr(0, colon) + "]";
    if (colon != std::string::npos) field += "." + rest.substr(colon + 2);
    return Problem::invalid(e.message, field);
  }
  if (e.where.rfind("body:", 0) == 0) {
    std::string at = e.where.substr(5);
    const auto colon = at.find(':');
    const std::string where = colon == std::string::npos ? "line " + at
                                                         : "line " + at.substr(0, colon) + ", column " + at.substr(colon + 1);
    return Problem{400, "malformed-yaml", "the request body is not valid YAML (" + where + "): " + e.message, ""};
  }
  return Problem{400, "malformed-yaml", "the request body holds no scenario: " + e.message, ""};
}

json scenario_set_json(const storage::ScenarioSet& s) {
  return {{"id", s.id},
          {"name", s.name},
          {"scenarios", s.count},
          {"count", s.count},
          {"created_at", s.created_at},
          {"url", "/v1/scenarios/" + std::to_string(s.id)}};
}

// An optional integer member in [lo, hi].
std::optional<Problem> opt_int(const json& j, const char* key, std::int64_t lo, std::int64_t hi, std::int64_t* out) {
  if (!j.contains(key) || j[key].is_null()) return std::nullopt;
  const json& v = j[key];
  if (!v.is_number_integer() || (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(hi)) ||
      v.get<std::int64_t>() < lo || v.get<std::int64_t>() > hi) {
    return Problem::invalid("must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]", key);
  }
  *out = v.get<std::int64_t>();
  return std::nullopt;
}

}  // namespace

// ---------------------------------------------------------------- scenarios

Reply Api::create_scenarios(const Call& c) {
  const std::string type = media_type(c.req);
  std::string name;
  std::vector<sim::Scenario> scenarios;
  if (is_yaml_type(type)) {
    std::string default_verb;
    if (c.req.has_param("verb")) {
      default_verb = c.req.get_param_value("verb");
      if (!sim::find_verb(default_verb)) {
        return Reply::fail(Problem::invalid("unknown WW2D verb '" + default_verb +
                                                "' (known: go, go_via, follow, intercept, avoid, meet)",
                                            "verb"));
      }
    }
    if (c.req.has_param("name")) name = c.req.get_param_value("name");
    auto parsed = sim::parse_scenarios_yaml(c.body, "body", default_verb);
    if (!parsed) return Reply::fail(yaml_problem(parsed.error()));
    scenarios = std::move(parsed).value();
  } else if (is_json_type(type)) {
    json j;
    if (auto e = json_body(c, &j)) return Reply::fail(*e);
    json list = json::array();
    std::string prefix;
    if (j.contains("scenarios")) {
      if (auto e = only_members(j, {"name", "scenarios"}, "")) return Reply::fail(*e);
      std::optional<std::string> n;
      if (auto e = opt_string(j, "name", &n, 256)) return Reply::fail(*e);
      if (n) name = *n;
      if (!j["scenarios"].is_array()) {
        return Reply::fail(Problem::invalid(std::string("expected an array of scenarios, got ") + j["scenarios"].type_name(),
                                            "scenarios"));
      }
      list = j["scenarios"];
      prefix = "scenarios";
    } else {
      list.push_back(j);  // a single scenario object
    }
    if (list.size() > kMaxScenarios) {
      return Reply::fail(Problem::invalid("at most " + std::to_string(kMaxScenarios) + " scenarios per set", "scenarios"));
    }
    for (std::size_t i = 0; i < list.size(); ++i) {
      auto s = sim::scenario_from_json(list[i]);
      if (!s) {
        const std::string at = prefix.empty() ? "" : prefix + "[" + std::to_string(i) + "]";
        const std::string& w = s.error().where;
        return Reply::fail(Problem::invalid(s.error().message, at.empty() ? w : w.empty() ? at : at + "." + w));
      }
      scenarios.push_back(std::move(s).value());
    }
  } else {
    return Reply::fail({415, "unsupported-media-type",
                        "send scenarios as application/yaml (the teacher files' format) or application/json",
                        "Content-Type"});
  }
  if (scenarios.empty()) return Reply::fail(Problem::invalid("give at least one scenario", "scenarios"));
  if (scenarios.size() > kMaxScenarios) {
    return Reply::fail(Problem::invalid("at most " + std::to_string(kMaxScenarios) + " scenarios per set", "scenarios"));
  }
  if (name.size() > 256) return Reply::fail(Problem::invalid("longer than 256 bytes", "name"));
  json stored = json::array();
  json verbs = json::array();
  json warnings = json::array();
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    stored.push_back(sim::scenario_to_json(scenarios[i]));
    verbs.push_back(scenarios[i].verb.empty() ? json(nullptr) : json(scenarios[i].verb));
    for (const auto& w : scenarios[i].warnings) warnings.push_back("scenarios[" + std::to_string(i) + "]: " + w);
  }
  if (name.empty()) name = scenarios.front().verb.empty() ? "scenarios" : scenarios.front().verb;
  std::optional<Problem> ip;
  auto idem = idempotency_of(c, &ip);
  if (ip) return Reply::fail(*ip);
  if (idem) {
    if (auto r = replay(idem->key, idem->fingerprint)) return *r;
  }
  auto set = store_.create_scenario_set(name, dump(stored), static_cast<std::int64_t>(scenarios.size()), idem);
  if (!set) {
    if (set.error().code == storage::StoreCode::kReplay && idem) {
      if (auto r = replay(idem->key, idem->fingerprint)) return *r;
    }
    return Reply::fail(Problem::from_store(set.error()));
  }
  json out = scenario_set_json(*set);
  out["verbs"] = std::move(verbs);
  out["warnings"] = std::move(warnings);
  Reply r = Reply::json(201, out);
  r.headers.emplace_back("Location", "/v1/scenarios/" + std::to_string(set->id));
  return r;
}

json Api::scenario_set_reply(const storage::ScenarioSet& s) const {
  json out = scenario_set_json(s);
  json verbs = json::array();
  const json list = json::parse(s.scenarios_json.value_or("[]"), nullptr, false);
  if (list.is_array()) {
    for (const auto& sc : list) {
      const bool named = sc.contains("verb") && sc["verb"].is_string() && !sc["verb"].get<std::string>().empty();
      verbs.push_back(named ? sc["verb"] : json(nullptr));
    }
  }
  out["verbs"] = std::move(verbs);
  out["warnings"] = json::array();
  return out;
}

Reply Api::list_scenarios(const Call& c) {
  storage::Page page;
  if (auto e = parse_page(c.req, &page)) return Reply::fail(*e);
  auto r = store_.list_scenario_sets(page);
  if (!r) return Reply::fail(Problem::from_store(r.error()));
  json items = json::array();
  for (const auto& s : r->items) items.push_back(scenario_set_json(s));
  return Reply::json(200, {{"scenario_sets", std::move(items)}, {"next_page_token", page_token(r->next_after_id)}});
}

Reply Api::get_scenarios(const Call& c) {
  auto id = parse_id(c.req.matches[1]);
  if (!id) return Reply::fail(Problem::not_found("scenario set ids are positive integers", "id"));
  auto s = store_.get_scenario_set(*id, true);
  if (!s) {
    Problem p = Problem::from_store(s.error());
    if (p.status == 404) p.field = "id";
    return Reply::fail(p);
  }
  json out = scenario_set_json(*s);
  out["scenarios"] = json::parse(s->scenarios_json.value_or("[]"), nullptr, false);
  return Reply::json(200, out);
}

// ---------------------------------------------------------------- executions

Reply Api::create_execution(const Call& c) { return submit_job(c, false); }

Reply Api::create_episode(const Call& c) { return submit_job(c, true); }

Reply Api::submit_job(const Call& c, bool episode) {
  const std::string verb_name = c.req.matches[1];
  json j;
  if (auto e = json_body(c, &j)) return Reply::fail(*e);
  if (auto e = only_members(j, {"scenario", "index", "binding", "planner", "iterations", "seed", "max_actions", "threads"}, "")) {
    return Reply::fail(*e);
  }
  auto verb = store_.get_verb(verb_name);
  if (!verb) return Reply::fail(Problem::from_store(verb.error()));

  ExecutionRequest req;
  std::int64_t scenario_id = 0;
  if (!j.contains("scenario")) return Reply::fail(Problem::invalid("missing member: the id of a scenario set (POST /v1/scenarios)", "scenario"));
  if (j["scenario"].is_string()) {
    auto id = parse_id(j["scenario"].get<std::string>());
    if (id) scenario_id = *id;
  } else if (j["scenario"].is_number_integer() && j["scenario"].get<std::int64_t>() > 0) {
    scenario_id = j["scenario"].get<std::int64_t>();
  }
  if (scenario_id <= 0) return Reply::fail(Problem::invalid("expected the id of a scenario set (a positive integer)", "scenario"));
  std::int64_t index = 0, iterations = req.iterations, seed = static_cast<std::int64_t>(req.seed);
  std::int64_t max_actions = req.max_actions, threads = req.threads;
  if (auto e = opt_int(j, "index", 0, 1'000'000, &index)) return Reply::fail(*e);
  if (auto e = opt_int(j, "iterations", 1, 10'000'000, &iterations)) return Reply::fail(*e);
  if (auto e = opt_int(j, "seed", 0, std::numeric_limits<std::int64_t>::max(), &seed)) return Reply::fail(*e);
  if (auto e = opt_int(j, "max_actions", 1, 1000, &max_actions)) return Reply::fail(*e);
  if (auto e = opt_int(j, "threads", 1, 64, &threads)) return Reply::fail(*e);
  std::optional<std::string> planner;
  if (auto e = opt_string(j, "planner", &planner)) return Reply::fail(*e);
  if (planner && *planner != "uct" && *planner != "ml") {
    return Reply::fail(Problem::invalid("planner must be uct (UCT over the verb's Verb FSMs) or ml (the maximum-likelihood "
                                        "baseline)", "planner"));
  }
  req.planner = planner.value_or("uct");
  req.iterations = static_cast<std::int32_t>(iterations);
  req.seed = static_cast<std::uint64_t>(seed);
  req.max_actions = static_cast<std::int32_t>(max_actions);
  req.threads = static_cast<std::int32_t>(threads);
  const sim::VerbInfo* info = sim::find_verb(verb->name);
  if (req.planner == "ml" && !info) {
    return Reply::fail(Problem::invalid("the ml planner needs a verb WW2D knows (go, go_via, follow, intercept, avoid, meet); "
                                        "'" + verb->name + "' is not one: use planner uct",
                                        "planner"));
  }

  // The scenario.
  auto set = store_.get_scenario_set(scenario_id, true);
  if (!set) return Reply::fail(Problem::from_store(set.error()));
  if (index >= set->count) {
    return Reply::fail(Problem::invalid("index " + std::to_string(index) + " is out of range: scenario set " +
                                            std::to_string(scenario_id) + " has " + std::to_string(set->count) +
                                            " scenarios (0-based)",
                                        "index"));
  }
  const json list = json::parse(set->scenarios_json.value_or("[]"), nullptr, false);
  if (!list.is_array() || static_cast<std::size_t>(index) >= list.size()) {
    return Reply::fail(Problem{500, "internal", "stored scenario set " + std::to_string(scenario_id) + " cannot be read", ""});
  }
  auto scenario = sim::scenario_from_json(list[static_cast<std::size_t>(index)]);
  if (!scenario) return Reply::fail(Problem{500, "internal", "stored scenario cannot be read: " + scenario.error().describe(), ""});

  // The binding: as given, the rest from the scenario's layout.
  RoleBinding given;
  if (j.contains("binding") && !j["binding"].is_null()) {
    if (auto e = parse_binding(j["binding"], "binding", &given)) return Reply::fail(*e);
  }
  for (const auto& [role, object] : given) {
    if (std::find(verb->roles.begin(), verb->roles.end(), role) == verb->roles.end()) {
      return Reply::fail(Problem::invalid("'" + role + "' is not a role of verb '" + verb->name + "' (roles: " +
                                          roles_list(verb->roles) + ")", "binding." + role));
    }
    if (!scenario->find(object)) {
      return Reply::fail(Problem::invalid("the scenario has no object named '" + object + "'", "binding." + role));
    }
  }
  std::optional<RoleBinding> layout;
  if (info) layout = sim::bind_roles(*scenario, verb->name);
  for (const auto& role : verb->roles) {
    auto g = std::find_if(given.begin(), given.end(), [&](const auto& p) { return p.first == role; });
    if (g != given.end()) {
      req.binding.push_back(*g);
      continue;
    }
    std::optional<std::string> object;
    if (layout) {
      auto l = std::find_if(layout->begin(), layout->end(), [&](const auto& p) { return p.first == role; });
      if (l != layout->end()) object = l->second;
    }
    if (!object) {
      return Reply::fail(Problem::invalid("role '" + role + "' has no object: the scenario does not name it; give binding." + role,
                                          "binding." + role));
    }
    req.binding.emplace_back(role, *object);
  }
  if (auto s = validate_binding(req.binding); !s) return Reply::fail(Problem::invalid(s.error().message, "binding"));
  if (info && req.planner == "ml") {
    for (const auto& r : info->roles) {
      if (std::find(verb->roles.begin(), verb->roles.end(), r) == verb->roles.end()) {
        return Reply::fail(Problem::invalid("the ml planner binds WW2D's roles of '" + verb->name + "' (" + roles_list(info->roles) +
                                            "); this verb's roles are " + roles_list(verb->roles), "planner"));
      }
    }
  }
  const auto actor = sim::controlled_agent(*scenario);
  if (!actor) return Reply::fail(Problem::invalid("the scenario has no agent to control", "scenario"));
  const std::string& actor_name = scenario->objects[*actor].name;
  if (info && std::find(verb->roles.begin(), verb->roles.end(), info->roles.front()) != verb->roles.end()) {
    const std::string& agent_role = info->roles.front();  // WW2D's verbs name the acting agent first
    auto a = std::find_if(req.binding.begin(), req.binding.end(), [&](const auto& p) { return p.first == agent_role; });
    if (a != req.binding.end() && a->second != actor_name) {
      return Reply::fail(Problem::invalid("the planner drives '" + actor_name + "', the scenario's controlled agent; bind " +
                                          agent_role + " to it, not to '" + a->second + "'", "binding." + agent_role));
    }
  }
  if (std::none_of(req.binding.begin(), req.binding.end(), [&](const auto& p) { return p.second == actor_name; })) {
    return Reply::fail(Problem::invalid("the planner drives '" + actor_name + "', the scenario's controlled agent; bind one of "
                                        "the roles (" + roles_list(verb->roles) + ") to it", "binding"));
  }

  // The model. A teaching episode may start from none (an empty model).
  auto pos = store_.get_model(verb->name, "vfsm-positive");
  if (!pos && !(episode && pos.error().code == storage::StoreCode::kNotFound)) {
    if (pos.error().code == storage::StoreCode::kNotFound) {
      return Reply::fail(Problem::conflict("verb '" + verb->name + "' has no Verb FSM yet: executing it needs at least one "
                                           "demonstration labelled success (POST /v1/verbs/" + verb->name + "/demonstrations)"));
    }
    return Reply::fail(Problem::from_store(pos.error()));
  }

  storage::NewExecution job{verb->name, scenario_id, static_cast<std::int32_t>(index), dump(req.to_json()), episode};
  std::optional<Problem> ip;
  job.idempotency = idempotency_of(c, &ip);
  if (ip) return Reply::fail(*ip);
  if (job.idempotency) {  // a retry of a queued job replays it, even when the queue is full now
    if (auto r = replay(job.idempotency->key, job.idempotency->fingerprint)) return *r;
  }
  Problem problem;
  auto rec = executions_.submit(job, &problem);
  if (!rec && job.idempotency && problem.status == 409 && problem.field == "Idempotency-Key") {  // a concurrent retry won
    if (auto r = replay(job.idempotency->key, job.idempotency->fingerprint)) return *r;
  }
  if (!rec) {
    Reply r = Reply::fail(problem);
    if (problem.status == 429 || problem.status == 503) r.headers.emplace_back("Retry-After", "5");
    return r;
  }
  Reply r = Reply::json(202, executions_.describe(*rec));
  r.headers.emplace_back("Location", "/v1/executions/" + std::to_string(rec->id));
  return r;
}

Reply Api::list_executions(const Call& c) {
  storage::ExecutionFilter f;
  if (auto e = parse_page(c.req, &f.page)) return Reply::fail(*e);
  if (c.req.has_param("verb")) f.verb = c.req.get_param_value("verb");
  if (c.req.has_param("status")) {
    f.status = storage::parse_job_status(c.req.get_param_value("status"));
    if (!f.status) {
      return Reply::fail(Problem::invalid("status must be queued, running, succeeded, failed, cancelled or interrupted", "status"));
    }
  }
  auto r = store_.list_executions(f);
  if (!r) return Reply::fail(Problem::from_store(r.error()));
  json items = json::array();
  for (const auto& e : r->items) {
    json d = executions_.describe(e);
    d.erase("trajectory");  // GET /v1/executions/{id} has it
    items.push_back(std::move(d));
  }
  return Reply::json(200, {{"executions", std::move(items)}, {"next_page_token", page_token(r->next_after_id)}});
}

Reply Api::list_episodes(const Call& c) {
  storage::ExecutionFilter f;
  if (auto e = parse_page(c.req, &f.page)) return Reply::fail(*e);
  f.verb = c.req.matches[1];
  f.episode = true;
  auto r = store_.list_executions(f);
  if (!r) return Reply::fail(Problem::from_store(r.error()));
  json items = json::array();
  for (const auto& e : r->items) {
    const json d = executions_.describe(e);
    json demo = nullptr;  // the robot's trace as a demonstration, with the teacher's label
    if (e.demonstration_id) {
      auto stored = store_.get_demonstration(*e.demonstration_id, false);
      if (stored) {
        demo = {{"id", stored->id}, {"label", stored->label ? json(storage::label_name(*stored->label)) : json(nullptr)},
                {"url", "/v1/demonstrations/" + std::to_string(stored->id)}};
      } else if (stored.error().code == storage::StoreCode::kNotFound) {
        demo = {{"id", *e.demonstration_id}, {"label", nullptr}, {"deleted", true}};
      } else {
        return Reply::fail(Problem::from_store(stored.error()));
      }
    }
    items.push_back({{"id", e.id},
                     {"execution_url", "/v1/executions/" + std::to_string(e.id)},
                     {"scenario", e.scenario_id},
                     {"index", e.index},
                     {"scenario_ref", episode_scenario_ref(e.scenario_id, e.index)},
                     {"status", d["status"]},
                     {"label", d["label"]},
                     {"actions", d["progress"]["actions"]},
                     {"planning_seconds", d["planning_seconds"]},
                     {"model_version", d["model_version"]},
                     {"planner", d["planner"]},
                     {"demonstration", std::move(demo)},
                     {"created_at", e.created_at},
                     {"finished_at", d["finished_at"]}});
  }
  return Reply::json(200, {{"verb", *f.verb}, {"episodes", std::move(items)}, {"next_page_token", page_token(r->next_after_id)}});
}

Reply Api::get_execution(const Call& c) {
  auto id = parse_id(c.req.matches[1]);
  if (!id) return Reply::fail(Problem::not_found("execution ids are positive integers", "id"));
  auto rec = store_.get_execution(*id);
  if (!rec) return Reply::fail(Problem::from_store(rec.error()));
  return Reply::json(200, executions_.describe(*rec));
}

Reply Api::execution_events(const Call& c) {
  auto id = parse_id(c.req.matches[1]);
  if (!id) return Reply::fail(Problem::not_found("execution ids are positive integers", "id"));
  std::int64_t after = 0;
  if (auto e = last_event_id(c.req, &after)) return Reply::fail(*e);
  Problem problem;
  auto log = executions_.events(*id, &problem);
  if (!log) return Reply::fail(problem);
  // Execution and recognition event connections share one bound: each holds an HTTP thread.
  if (!streams_.acquire_connection()) return too_many_event_connections("poll GET /v1/executions/" + std::to_string(*id));
  Reply r;
  r.raw = [this, log, after](httplib::Response& res) {
    write_sse(
        res, after,
        [log](std::int64_t* cursor, bool* finished) { return log->next(cursor, std::chrono::milliseconds(500), finished); },
        [this] { return draining(); }, [this] { streams_.release_connection(); });
  };
  return r;
}

Reply Api::cancel_execution(const Call& c) {
  auto id = parse_id(c.req.matches[1]);
  if (!id) return Reply::fail(Problem::not_found("execution ids are positive integers", "id"));
  Problem problem;
  auto out = executions_.cancel(*id, &problem);
  if (!out) return Reply::fail(problem);
  return Reply::json(202, *out);
}

}  // namespace verbd::api
