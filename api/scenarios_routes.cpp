// The scenario routes: POST /v1/scenarios (the teacher's YAML, or JSON),
// GET /v1/scenarios and GET /v1/scenarios/{id}. A scenario set is what an
// execution job runs on (executions_routes.cpp).
#include <httplib.h>

#include "api/api.h"
#include "api/input.h"
#include "api/views.h"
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

}  // namespace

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
    // A YAML node costs hundreds of bytes once built: bound them first.
    if (auto e = check_yaml_shape(c.body, options_.work_limits)) return Reply::fail(*e);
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
  std::optional<storage::IdempotencyKey> idem;
  if (auto e = idempotency_of(c, &idem)) return Reply::fail(*e);
  if (auto r = replay(idem)) return *r;
  auto set = store_.create_scenario_set(name, dump(stored), static_cast<std::int64_t>(scenarios.size()), idem);
  if (!set) return refused_create(set.error(), idem);
  json out = scenario_set_json(*set);
  out["verbs"] = std::move(verbs);
  out["warnings"] = std::move(warnings);
  Reply r = Reply::json(201, out);
  r.headers.emplace_back("Location", "/v1/scenarios/" + std::to_string(set->id));
  return r;
}

Reply Api::list_scenarios(const Call& c) {
  storage::Page page;
  if (auto e = parse_page(c.req, &page)) return Reply::fail(*e);
  auto r = store_.list_scenario_sets(page);
  if (!r) return Reply::fail(problem_from(r.error()));
  json items = json::array();
  for (const auto& s : r->items) items.push_back(scenario_set_json(s));
  return Reply::json(200, {{"scenario_sets", std::move(items)}, {"next_page_token", page_token(r->next_after_id)}});
}

Reply Api::get_scenarios(const Call& c) {
  auto id = parse_id(c.req.matches[1]);
  if (!id) return Reply::fail(Problem::not_found("scenario set ids are positive integers", "id"));
  auto s = store_.get_scenario_set(*id, true);
  if (!s) {
    Problem p = problem_from(s.error());
    if (p.status == 404) p.field = "id";
    return Reply::fail(p);
  }
  json out = scenario_set_json(*s);
  out["scenarios"] = json::parse(s->scenarios_json.value_or("[]"), nullptr, false);
  return Reply::json(200, out);
}

}  // namespace verbd::api
