// SqliteStore: scenario sets (the `scenarios` table), the scenarios
// execution jobs run in. Their writes are job-only: no model depends on them.
#include "storage/sqlite_store_internal.h"

namespace verbd::storage {

namespace {

constexpr const char* kScenarioColumns = "id, name, count, created_at";

ScenarioSet scenario_set_from_row(const Query& q) {
  return ScenarioSet{q.int64(0), q.text(1), q.int64(2), q.text(3), std::nullopt};
}

}  // namespace

Result<ScenarioSet> SqliteStore::create_scenario_set(const std::string& name, const std::string& scenarios_json,
                                                          std::int64_t count, const std::optional<IdempotencyKey>& idem) {
  return write<Result<ScenarioSet>>(
      [&](SqliteDb& db) -> Result<ScenarioSet> {
        auto q = db.query("INSERT INTO scenarios(name, scenarios, count, created_at) VALUES (?1, ?2, ?3, ?4)");
        q.bind(1, name).bind(2, scenarios_json).bind(3, count).bind(4, now_rfc3339());
        if (!q.run()) return from_query(q, "storing scenarios");
        const auto id = db.last_insert_rowid();
        if (idem) {
          auto c = claim_idempotency(db, *idem, "scenarios", {id});
          if (!c) return c.error();
        }
        auto r = db.query(std::string("SELECT ") + kScenarioColumns + " FROM scenarios WHERE id = ?1");
        r.bind(1, id);
        if (!r.step()) return from_query(r, "reading scenarios");
        return scenario_set_from_row(r);
      },
      true);
}

Result<Paged<ScenarioSet>> SqliteStore::list_scenario_sets(const Page& page) {
  VERBD_READER(r);
  auto q = r->query(std::string("SELECT ") + kScenarioColumns + " FROM scenarios WHERE id > ?1 ORDER BY id LIMIT ?2");
  q.bind(1, page.after_id).bind(2, std::int64_t{page.size} + 1);
  std::vector<ScenarioSet> rows;
  while (q.step()) rows.push_back(scenario_set_from_row(q));
  if (q.error()) return from_query(q, "listing scenarios");
  return page_of(std::move(rows), page);
}

Result<ScenarioSet> SqliteStore::get_scenario_set(std::int64_t id, bool with_scenarios) {
  VERBD_READER(r);
  auto q = r->query(std::string("SELECT ") + kScenarioColumns + ", scenarios FROM scenarios WHERE id = ?1");
  q.bind(1, id);
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading scenarios");
    return Error{ErrorCode::kNotFound, "no scenario set " + std::to_string(id), "scenario"};
  }
  ScenarioSet s = scenario_set_from_row(q);
  if (with_scenarios) s.scenarios_json = q.text(4);
  return s;
}

}  // namespace verbd::storage
