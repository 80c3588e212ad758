// The routes of execution jobs (issue #6 §5): POST
// /v1/verbs/{verb}/executions, GET /v1/executions[/{id}], GET
// /v1/executions/{id}/events (SSE) and POST /v1/executions/{id}:cancel.
// Everything a job needs is checked here, at POST time, so that a queued
// job fails only when the store changed under it. The jobs themselves run
// in server/jobs/executions.h.
#include <httplib.h>

#include <algorithm>
#include <limits>

#include "api/api.h"
#include "api/input.h"
#include "api/sse.h"
#include "core/sim/scenario.h"

namespace verbd::api {

using namespace input;
using nlohmann::json;

namespace {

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

Reply Api::create_execution(const Call& c) { return submit_job(c, false); }


Reply Api::submit_job(const Call& c, bool episode) {
  const std::string verb_name = c.req.matches[1];
  json j;
  if (auto e = json_body(c, &j)) return Reply::fail(*e);
  if (auto e = only_members(j, {"scenario", "index", "binding", "planner", "iterations", "seed", "max_actions", "threads"}, "")) {
    return Reply::fail(*e);
  }
  auto verb = store_.find_verb(verb_name);
  if (!verb) return Reply::fail(problem_from(verb.error()));

  jobs::ExecutionRequest req;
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
  std::int64_t max_actions = 0, threads = req.threads;
  if (auto e = opt_int(j, "index", 0, 1'000'000, &index)) return Reply::fail(*e);
  if (auto e = opt_int(j, "iterations", 1, 10'000'000, &iterations)) return Reply::fail(*e);
  if (auto e = opt_int(j, "seed", 0, std::numeric_limits<std::int64_t>::max(), &seed)) return Reply::fail(*e);
  if (auto e = opt_int(j, "max_actions", 1, 1000, &max_actions)) return Reply::fail(*e);
  if (auto e = opt_int(j, "threads", 1, 64, &threads)) return Reply::fail(*e);
  // Every iteration of every planner thread adds to a search tree that lives
  // for the whole decision: bound their product.
  const auto planning_limit = options_.work_limits.max_planning_iterations;
  if (iterations * threads > planning_limit) {
    return Reply::fail(too_much_work("iterations x threads (" + std::to_string(iterations) + " x " +
                                         std::to_string(threads) + ")",
                                     static_cast<std::size_t>(iterations * threads),
                                     static_cast<std::size_t>(planning_limit), "max-planning-iterations",
                                     j.contains("threads") ? "threads" : "iterations"));
  }
  std::optional<std::string> planner;
  if (auto e = opt_string(j, "planner", &planner)) return Reply::fail(*e);
  const auto planner_kind = parse_planner(planner.value_or("uct"));
  if (!planner_kind) {
    return Reply::fail(Problem::invalid("planner must be uct (UCT over the verb's Verb FSMs) or ml (the maximum-likelihood "
                                        "baseline)", "planner"));
  }
  req.planner = *planner_kind;
  req.iterations = static_cast<std::int32_t>(iterations);
  req.seed = static_cast<std::uint64_t>(seed);
  // Without max_actions the job runs for the scene's horizon (sim::scene_horizon).
  if (j.contains("max_actions")) req.max_actions = static_cast<std::int32_t>(max_actions);
  req.threads = static_cast<std::int32_t>(threads);
  const sim::VerbInfo* info = sim::find_verb(verb->name);
  if (req.planner == PlannerKind::kMl && !info) {
    return Reply::fail(Problem::invalid("the ml planner needs a verb WW2D knows (go, go_via, follow, intercept, avoid, meet); "
                                        "'" + verb->name + "' is not one: use planner uct",
                                        "planner"));
  }

  // The scenario.
  auto set = store_.get_scenario_set(scenario_id, true);
  if (!set) return Reply::fail(problem_from(set.error()));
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
  if (auto s = check_roles_of(verb->name, verb->roles, given); !s) return Reply::fail(problem_from(s.error()));
  for (const auto& [role, object] : given) {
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
  if (info && req.planner == PlannerKind::kMl) {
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

  // The model. A teaching episode may start from none (an empty model); a
  // job whose verb has training pending waits for it (it may bring the
  // first Verb FSM).
  req.model_change = verb->changes;
  const bool pending = verb->changes > verb->trained_through;
  auto pos = store_.get_model(verb->name, ModelKind::kVfsmPositive);
  if (!pos && !((episode || pending) && pos.error().code == ErrorCode::kNotFound)) {
    if (pos.error().code == ErrorCode::kNotFound) {
      return Reply::fail(Problem::conflict("verb '" + verb->name + "' has no Verb FSM yet: executing it needs at least one "
                                           "demonstration labelled success (POST /v1/verbs/" + verb->name + "/demonstrations)"));
    }
    return Reply::fail(problem_from(pos.error()));
  }

  storage::NewExecution job{verb->name, scenario_id, static_cast<std::int32_t>(index), dump(req.to_json()), episode};
  if (auto e = idempotency_of(c, &job.idempotency)) return Reply::fail(*e);
  // A retry of a queued job replays it, even when the queue is full now.
  if (auto r = replay(job.idempotency)) return *r;
  auto rec = executions_.submit(job);
  if (!rec) {
    const Error& e = rec.error();
    const Problem problem = e.where == jobs::kQueueFull      ? Problem{429, jobs::kQueueFull, e.message, ""}
                            : e.where == jobs::kShuttingDown ? Problem{503, jobs::kShuttingDown, e.message, ""}
                                                             : problem_from(e);
    if (problem.status == 409 && problem.field == "Idempotency-Key") {  // a concurrent retry won
      if (auto r = replay(job.idempotency)) return *r;
    }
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
  if (!r) return Reply::fail(problem_from(r.error()));
  json items = json::array();
  for (const auto& e : r->items) {
    json d = executions_.describe(e);
    d.erase("trajectory");  // GET /v1/executions/{id} has it
    items.push_back(std::move(d));
  }
  return Reply::json(200, {{"executions", std::move(items)}, {"next_page_token", page_token(r->next_after_id)}});
}

Reply Api::get_execution(const Call& c) {
  auto id = parse_id(c.req.matches[1]);
  if (!id) return Reply::fail(Problem::not_found("execution ids are positive integers", "id"));
  auto rec = store_.get_execution(*id);
  if (!rec) return Reply::fail(problem_from(rec.error()));
  return Reply::json(200, executions_.describe(*rec));
}

Reply Api::execution_events(const Call& c) {
  auto id = parse_id(c.req.matches[1]);
  if (!id) return Reply::fail(Problem::not_found("execution ids are positive integers", "id"));
  std::int64_t after = 0;
  if (auto e = last_event_id(c.req, &after)) return Reply::fail(*e);
  auto events = executions_.events(*id);
  if (!events && events.error().where == jobs::kLogEvicted) {
    return Reply::fail(Problem{410, jobs::kLogEvicted, events.error().message, ""});
  }
  if (!events) return Reply::fail(problem_from(events.error()));
  jobs::Executions::EventReader reader = std::move(events).value();
  // Execution and recognition event connections share one bound: each holds an HTTP thread.
  if (auto refused = event_connection_refused(streams_.acquire_connection(c.client),
                                              "poll GET /v1/executions/" + std::to_string(*id))) {
    return *refused;
  }
  Reply r;
  r.raw = [this, reader = std::move(reader), after, client = c.client](httplib::Response& res) {
    write_sse(
        res, after,
        [reader](std::int64_t* cursor, bool* finished) { return reader(cursor, std::chrono::milliseconds(500), finished); },
        [this] { return draining(); }, [this, client] { streams_.release_connection(client); });
  };
  return r;
}

Reply Api::cancel_execution(const Call& c) {
  auto id = parse_id(c.req.matches[1]);
  if (!id) return Reply::fail(Problem::not_found("execution ids are positive integers", "id"));
  auto out = executions_.cancel(*id);
  if (!out) return Reply::fail(problem_from(out.error()));
  return Reply::json(202, *out);
}

}  // namespace verbd::api
