// PgStore: verbs (the `verbs` table).
#include "storage/pg_store_internal.h"

namespace verbd::storage {

namespace {

// Columns of a Verb with its demonstration count and the count of each
// label, from `verbs v` (one pass over the verb's demonstrations, from the
// index on (verb_id, label, id)).
constexpr const char* kVerbSelect =
    "SELECT v.id, v.name, v.roles, v.created_at, c.n, c.s, c.vi, c.ne, v.changes, v.trained_through FROM verbs v "
    "CROSS JOIN LATERAL (SELECT count(*) n, count(*) FILTER (WHERE d.label = 'success') s, "
    "count(*) FILTER (WHERE d.label = 'violation') vi, count(*) FILTER (WHERE d.label = 'neither') ne "
    "FROM demonstrations d WHERE d.verb_id = v.id) c";
// The same without the counts, which cost O(demonstrations): for writes.
constexpr const char* kVerbSelectUncounted =
    "SELECT v.id, v.name, v.roles, v.created_at, 0, 0, 0, 0, v.changes, v.trained_through FROM verbs v";

Verb verb_from_row(const PgRows& r, int i) {
  Verb v{r.int64(i, 0), r.text(i, 1), parse_roles(r.text(i, 2)), r.text(i, 3), r.int64(i, 4), {}, r.int64(i, 8),
         r.int64(i, 9)};
  v.labels.success = r.int64(i, 5);
  v.labels.violation = r.int64(i, 6);
  v.labels.neither = r.int64(i, 7);
  v.labels.unlabelled = v.demonstrations - v.labels.success - v.labels.violation - v.labels.neither;
  return v;
}

}  // namespace

Result<Verb> PgStore::verb_row(PgConn& c, const std::string& name, bool counted, bool lock) {
  auto q = c.query(std::string(counted ? kVerbSelect : kVerbSelectUncounted) + " WHERE v.name = $1" +
                       (lock ? " FOR UPDATE OF v" : ""),
                   PgParams().add(name));
  VERBD_PG_TRY(q);
  if (q->empty()) return Error{ErrorCode::kNotFound, "no verb named '" + name + "'", "verb"};
  return verb_from_row(*q, 0);
}

Result<Verb> PgStore::create_verb(const std::string& name, const std::vector<std::string>& roles,
                                  const std::optional<IdempotencyKey>& idem) {
  return write<Result<Verb>>([&](PgConn& c, WriteEffects& fx) -> Result<Verb> {
    // The unique name decides between two processes creating it at once:
    // the second waits for the first's commit, then inserts nothing.
    auto q = c.query(
        "INSERT INTO verbs(name, roles, created_at) VALUES ($1, $2, $3) ON CONFLICT (name) DO NOTHING RETURNING id",
        PgParams().add(name).add(roles_json(roles)).add(now_rfc3339()));
    VERBD_PG_TRY(q);
    if (q->empty()) return Error{ErrorCode::kConflict, "a verb named '" + name + "' already exists", "name"};
    const auto id = q->int64(0, 0);
    fx.models_changed = true;  // the set of verbs the model snapshots cover
    if (idem) {
      if (auto cl = claim_idempotency(c, *idem, "verb", {id}); !cl) return cl.error();
    }
    return verb_row(c, name, true);
  });
}

Status PgStore::delete_verb(const std::string& name) {
  return write<Status>([&](PgConn& c, WriteEffects& fx) -> Status {
    auto q = c.query("DELETE FROM verbs WHERE name = $1 RETURNING id", PgParams().add(name));
    VERBD_PG_TRY(q);
    if (q->empty()) return Error{ErrorCode::kNotFound, "no verb named '" + name + "'", "verb"};
    fx.models_changed = true;
    return Status::Ok();
  });
}

Result<std::vector<Verb>> PgStore::list_verbs() {
  return read<Result<std::vector<Verb>>>([&](PgConn& c) -> Result<std::vector<Verb>> {
    auto q = c.query(std::string(kVerbSelect) + " ORDER BY v.name COLLATE \"C\"");
    VERBD_PG_TRY(q);
    std::vector<Verb> out;
    for (int i = 0; i < q->size(); ++i) out.push_back(verb_from_row(*q, i));
    return out;
  });
}

Result<Paged<Verb>> PgStore::list_verbs(const Page& page) {
  return read<Result<Paged<Verb>>>([&](PgConn& c) -> Result<Paged<Verb>> {
    auto q = c.query(std::string(kVerbSelect) + " WHERE v.id > $1 ORDER BY v.id LIMIT $2",
                     PgParams().add(page.after_id).add(std::int64_t{page.size} + 1));
    VERBD_PG_TRY(q);
    std::vector<Verb> out;
    for (int i = 0; i < q->size(); ++i) out.push_back(verb_from_row(*q, i));
    return page_of(std::move(out), page);
  });
}

Result<Verb> PgStore::get_verb(const std::string& name) {
  return read<Result<Verb>>([&](PgConn& c) { return verb_row(c, name, true); });
}

Result<Verb> PgStore::find_verb(const std::string& name) {
  return read<Result<Verb>>([&](PgConn& c) { return verb_row(c, name, false); });
}

Result<Verb> PgStore::get_verb_by_id(std::int64_t id) {
  return read<Result<Verb>>([&](PgConn& c) -> Result<Verb> {
    auto q = c.query(std::string(kVerbSelect) + " WHERE v.id = $1", PgParams().add(id));
    VERBD_PG_TRY(q);
    if (q->empty()) return Error{ErrorCode::kNotFound, "no verb " + std::to_string(id), "verb"};
    return verb_from_row(*q, 0);
  });
}

}  // namespace verbd::storage
