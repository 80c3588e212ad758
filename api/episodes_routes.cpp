// The teaching-episode routes: POST /v1/verbs/{verb}/episodes (an
// execution job whose successful robot trace becomes a demonstration) and
// GET /v1/verbs/{verb}/episodes (the verb's episodes with the label the
// teacher gave each trace).
#include <httplib.h>

#include "api/api.h"
#include "api/input.h"

namespace verbd::api {

using namespace input;
using nlohmann::json;

Reply Api::create_episode(const Call& c) { return submit_job(c, true); }


Reply Api::list_episodes(const Call& c) {
  storage::ExecutionFilter f;
  if (auto e = parse_page(c.req, &f.page)) return Reply::fail(*e);
  f.verb = c.req.matches[1];
  f.episode = true;
  auto r = store_.list_executions(f);
  if (!r) return Reply::fail(problem_from(r.error()));
  json items = json::array();
  for (const auto& e : r->items) {
    const json d = executions_.describe(e);
    json demo = nullptr;  // the robot's trace as a demonstration, with the teacher's label
    if (e.demonstration_id) {
      auto stored = store_.get_demonstration(*e.demonstration_id, false);
      if (stored) {
        demo = {{"id", stored->id}, {"label", stored->label ? json(label_name(*stored->label)) : json(nullptr)},
                {"url", "/v1/demonstrations/" + std::to_string(stored->id)}};
      } else if (stored.error().code == ErrorCode::kNotFound) {
        demo = {{"id", *e.demonstration_id}, {"label", nullptr}, {"deleted", true}};
      } else {
        return Reply::fail(problem_from(stored.error()));
      }
    }
    items.push_back({{"id", e.id},
                     {"execution_url", "/v1/executions/" + std::to_string(e.id)},
                     {"scenario", e.scenario_id},
                     {"index", e.index},
                     {"scenario_ref", jobs::episode_scenario_ref(e.scenario_id, e.index)},
                     {"status", d["status"]},
                     {"label", d["label"]},
                     {"actions", d["progress"]["actions"]},
                     {"max_actions", d["max_actions"]},
                     {"planning_seconds", d["planning_seconds"]},
                     {"model_version", d["model_version"]},
                     {"planner", d["planner"]},
                     {"demonstration", std::move(demo)},
                     {"created_at", e.created_at},
                     {"finished_at", d["finished_at"]}});
  }
  return Reply::json(200, {{"verb", *f.verb}, {"episodes", std::move(items)}, {"next_page_token", page_token(r->next_after_id)}});
}

}  // namespace verbd::api
