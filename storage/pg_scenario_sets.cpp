// PgStore: scenario sets (the `scenarios` table). Their writes are
// job-only: no model depends on them.
#include "storage/pg_store_internal.h"

namespace verbd::storage {

namespace {

constexpr const char* kScenarioColumns = "id, name, count, created_at";

ScenarioSet scenario_set_from_row(const PgRows& r, int i) {
  return ScenarioSet{r.int64(i, 0), r.text(i, 1), r.int64(i, 2), r.text(i, 3), std::nullopt};
}

}  // namespace

Result<ScenarioSet> PgStore::create_scenario_set(const std::string& name, const std::string& scenarios_json,
                                                 std::int64_t count, const std::optional<IdempotencyKey>& idem) {
  return write<Result<ScenarioSet>>(
      [&](PgConn& c, WriteEffects&) -> Result<ScenarioSet> {
        auto q = c.query(std::string("INSERT INTO scenarios(name, scenarios, count, created_at) VALUES ($1, $2, $3, $4) "
                                     "RETURNING ") +
                             kScenarioColumns,
                         PgParams().add(name).add(scenarios_json).add(count).add(now_rfc3339()));
        VERBD_PG_TRY(q);
        ScenarioSet s = scenario_set_from_row(*q, 0);
        if (idem) {
          if (auto cl = claim_idempotency(c, *idem, "scenarios", {s.id}); !cl) return cl.error();
        }
        return s;
      },
      true);
}

Result<Paged<ScenarioSet>> PgStore::list_scenario_sets(const Page& page) {
  return read<Result<Paged<ScenarioSet>>>([&](PgConn& c) -> Result<Paged<ScenarioSet>> {
    auto q = c.query(std::string("SELECT ") + kScenarioColumns + " FROM scenarios WHERE id > $1 ORDER BY id LIMIT $2",
                     PgParams().add(page.after_id).add(std::int64_t{page.size} + 1));
    VERBD_PG_TRY(q);
    std::vector<ScenarioSet> rows;
    for (int i = 0; i < q->size(); ++i) rows.push_back(scenario_set_from_row(*q, i));
    return page_of(std::move(rows), page);
  });
}

Result<ScenarioSet> PgStore::get_scenario_set(std::int64_t id, bool with_scenarios) {
  return read<Result<ScenarioSet>>([&](PgConn& c) -> Result<ScenarioSet> {
    auto q = c.query(std::string("SELECT ") + kScenarioColumns + (with_scenarios ? ", scenarios" : "") +
                         " FROM scenarios WHERE id = $1",
                     PgParams().add(id));
    VERBD_PG_TRY(q);
    if (q->empty()) return Error{ErrorCode::kNotFound, "no scenario set " + std::to_string(id), "scenario"};
    ScenarioSet s = scenario_set_from_row(*q, 0);
    if (with_scenarios) s.scenarios_json = q->text(0, 4);
    return s;
  });
}

}  // namespace verbd::storage
