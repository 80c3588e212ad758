// Idempotent creates: a POST with an Idempotency-Key that was used before
// answers what the first one created (Idempotency-Replayed: true), read back
// from the store, or 422 when the key was used for a different request.
#include <httplib.h>

#include "api/api.h"
#include "api/input.h"
#include "api/views.h"

namespace verbd::api {

using namespace input;
using nlohmann::json;

std::optional<Reply> Api::replay(const std::string& key, const std::string& fingerprint,
                                 std::optional<std::chrono::milliseconds> wait) {
  auto rec = store_.find_idempotency(key);
  if (!rec) return Reply::fail(problem_from(rec.error()));
  if (!rec->has_value()) return std::nullopt;
  const auto& r = **rec;
  if (r.fingerprint != fingerprint) {
    return Reply::fail({422, "idempotency-key-reused",
                        "this Idempotency-Key was used for a different request; use a new key", "Idempotency-Key"});
  }
  Reply out;
  if (r.kind == "verb" && !r.ids.empty()) {
    auto v = store_.get_verb_by_id(r.ids.front());
    if (!v) return Reply::fail(problem_from(v.error()));
    out = Reply::json(201, verb_view(*v));
  } else if (r.kind == "demonstration" && !r.ids.empty()) {
    auto d = store_.get_demonstration(r.ids.front(), false);
    if (!d) return Reply::fail(problem_from(d.error()));
    json j = demo_json(*d);
    add_training(j, d->verb, d->change, wait);  // from the training state now
    out = Reply::json(201, j);
  } else if ((r.kind == "execution" || r.kind == "episode") && !r.ids.empty()) {
    auto e = store_.get_execution(r.ids.front());
    if (!e) return Reply::fail(problem_from(e.error()));
    out = Reply::json(202, executions_.describe(*e));  // as it is now: a retry sees the job's progress
    out.headers.emplace_back("Location", "/v1/executions/" + std::to_string(e->id));
  } else if (r.kind == "scenarios" && !r.ids.empty()) {
    auto s = store_.get_scenario_set(r.ids.front(), true);
    if (!s) return Reply::fail(problem_from(s.error()));
    out = Reply::json(201, created_scenario_set_json(*s));
    out.headers.emplace_back("Location", "/v1/scenarios/" + std::to_string(s->id));
  } else {
    json j{{"imported", r.ids.size()}, {"demonstrations", r.ids}};
    // Every demonstration of one import shares its change; its last one says which.
    if (!r.ids.empty()) {
      if (auto d = store_.get_demonstration(r.ids.back(), false)) {
        j["verb"] = d->verb;
        add_training(j, d->verb, d->change, wait);
      }
    }
    out = Reply::json(201, j);
  }
  out.headers.emplace_back("Idempotency-Replayed", "true");
  return out;
}


std::optional<Reply> Api::replay(const std::optional<storage::IdempotencyKey>& key,
                                 std::optional<std::chrono::milliseconds> wait) {
  if (!key) return std::nullopt;
  return replay(key->key, key->fingerprint, wait);
}

Reply Api::refused_create(const Error& e, const std::optional<storage::IdempotencyKey>& key) {
  if (e.code == ErrorCode::kReplay) {
    if (auto r = replay(key)) return *r;
  }
  return Reply::fail(problem_from(e));
}

}  // namespace verbd::api
