// SqliteStore: verbs (the `verbs` table).
#include <sstream>

#include "storage/sqlite_store_internal.h"

namespace verbd::storage {

namespace {

// Columns of a Verb, with its demonstration count and the count of each
// label, from `verbs v`: one pass over the verb's demonstrations (SQLite has
// no lateral join, so the four counts come back as one text "n s v e").
constexpr const char* kVerbSelect =
    "SELECT id, name, roles, created_at, (SELECT printf('%d %d %d %d', count(*), coalesce(sum(d.label = 'success'), 0), "
    "coalesce(sum(d.label = 'violation'), 0), coalesce(sum(d.label = 'neither'), 0)) "
    "FROM demonstrations d WHERE d.verb_id = v.id), changes, trained_through FROM verbs v";
// The same without the counts, which cost O(demonstrations): for writes.
constexpr const char* kVerbSelectUncounted =
    "SELECT id, name, roles, created_at, '0 0 0 0', changes, trained_through FROM verbs v";

Verb verb_from_row(const Query& q) {
  Verb v{q.int64(0), q.text(1), parse_roles(q.text(2)), q.text(3), 0, {}, q.int64(5), q.int64(6)};
  std::istringstream counts(q.text(4));
  counts >> v.demonstrations >> v.labels.success >> v.labels.violation >> v.labels.neither;
  v.labels.unlabelled = v.demonstrations - v.labels.success - v.labels.violation - v.labels.neither;
  return v;
}

}  // namespace

Result<Verb> SqliteStore::verb_row(SqliteDb& db, const std::string& name, bool counted) {
  auto q = db.query(std::string(counted ? kVerbSelect : kVerbSelectUncounted) + " WHERE name = ?1");
  q.bind(1, name);
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading verb");
    return Error{ErrorCode::kNotFound, "no verb named '" + name + "'", "verb"};
  }
  return verb_from_row(q);
}

Result<Verb> SqliteStore::create_verb(const std::string& name, const std::vector<std::string>& roles,
                                      const std::optional<IdempotencyKey>& idem) {
  return write<Result<Verb>>([&](SqliteDb& db) -> Result<Verb> {
    auto q = db.query("INSERT INTO verbs(name, roles, created_at) VALUES (?1, ?2, ?3) ON CONFLICT(name) DO NOTHING");
    q.bind(1, name).bind(2, roles_json(roles)).bind(3, now_rfc3339());
    if (!q.run()) return from_query(q, "creating verb");
    if (db.changes() == 0) {
      return Error{ErrorCode::kConflict, "a verb named '" + name + "' already exists", "name"};
    }
    const auto id = db.last_insert_rowid();
    models_changed_ = true;  // the set of verbs the model snapshots cover
    if (idem) {
      auto c = claim_idempotency(db, *idem, "verb", {id});
      if (!c) return c.error();
    }
    return verb_row(db, name);
  });
}

Status SqliteStore::delete_verb(const std::string& name) {
  return write<Status>([&](SqliteDb& db) -> Status {
    auto v = verb_row(db, name);
    if (!v) return v.error();
    auto q = db.query("DELETE FROM verbs WHERE id = ?1");
    q.bind(1, v->id);
    if (!q.run()) return from_query(q, "deleting verb");
    models_changed_ = true;
    return Status::Ok();
  });
}

Result<std::vector<Verb>> SqliteStore::list_verbs() {
  VERBD_READER(r);
  auto q = r->query(std::string(kVerbSelect) + " ORDER BY name");
  std::vector<Verb> out;
  while (q.step()) out.push_back(verb_from_row(q));
  if (q.error()) return from_query(q, "listing verbs");
  return out;
}

Result<Paged<Verb>> SqliteStore::list_verbs(const Page& page) {
  VERBD_READER(r);
  auto q = r->query(std::string(kVerbSelect) + " WHERE id > ?1 ORDER BY id LIMIT ?2");
  q.bind(1, page.after_id).bind(2, std::int64_t{page.size} + 1);
  std::vector<Verb> out;
  while (q.step()) out.push_back(verb_from_row(q));
  if (q.error()) return from_query(q, "listing verbs");
  return page_of(std::move(out), page);
}

Result<Verb> SqliteStore::get_verb(const std::string& name) {
  VERBD_READER(r);
  return verb_row(*r.get(), name);
}

Result<Verb> SqliteStore::find_verb(const std::string& name) {
  VERBD_READER(r);
  return verb_row(*r.get(), name, false);
}

Result<Verb> SqliteStore::get_verb_by_id(std::int64_t id) {
  VERBD_READER(r);
  auto q = r->query(std::string(kVerbSelect) + " WHERE id = ?1");
  q.bind(1, id);
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading verb");
    return Error{ErrorCode::kNotFound, "no verb " + std::to_string(id), "verb"};
  }
  return verb_from_row(q);
}

}  // namespace verbd::storage
