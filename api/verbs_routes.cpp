// The verb routes: POST/GET /v1/verbs (paged, in creation order), GET/DELETE /v1/verbs/{verb}.
#include <httplib.h>

#include <algorithm>

#include "api/api.h"
#include "api/input.h"
#include "api/views.h"

namespace verbd::api {

using namespace input;
using nlohmann::json;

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
  std::optional<storage::IdempotencyKey> idem;
  if (auto e = idempotency_of(c, &idem)) return Reply::fail(*e);
  if (auto r = replay(idem)) return *r;
  auto v = store_.create_verb(j["name"].get<std::string>(), roles, idem);
  if (!v) return refused_create(v.error(), idem);
  Reply r = Reply::json(201, verb_view(*v));
  r.headers.emplace_back("Location", "/v1/verbs/" + v->name);
  return r;
}

Reply Api::list_verbs(const Call& c) {
  storage::Page page;
  if (auto e = parse_page(c.req, &page)) return Reply::fail(*e);
  auto vs = store_.list_verbs(page);
  if (!vs) return Reply::fail(problem_from(vs.error()));
  json items = json::array();
  for (const auto& v : vs->items) items.push_back(verb_view(v));
  return Reply::json(200, {{"verbs", std::move(items)}, {"next_page_token", page_token(vs->next_after_id)}});
}

Reply Api::get_verb(const Call& c) {
  auto v = store_.get_verb(c.req.matches[1]);
  if (!v) return Reply::fail(problem_from(v.error()));
  return Reply::json(200, verb_view(*v));
}

Reply Api::delete_verb(const Call& c) {
  auto v = store_.get_verb(c.req.matches[1]);
  if (!v) return Reply::fail(problem_from(v.error()));
  auto d = store_.delete_verb(c.req.matches[1]);
  if (!d) return Reply::fail(problem_from(d.error()));
  // Releases whoever waits on it; its id may be reused by the next verb.
  trainer_.verb_deleted(v->id);
  Reply r;
  r.status = 204;
  return r;
}

}  // namespace verbd::api
