// SqliteStore: demonstrations (the `demonstrations` table). Every write
// that changes which demonstrations are labelled success or violation bumps
// the verb's change counter and stamps the demonstration with it
// (labelled_change); a deleted labelled one leaves a training_removals row.
// Nothing here trains (server/jobs/trainer.h does).
#include <algorithm>

#include "storage/sqlite_store_internal.h"

namespace verbd::storage {

namespace {

constexpr const char* kDemoColumns =
    "d.id, v.name, d.source, d.label, d.binding, d.trace_format, d.steps, d.fluents, d.scenario, "
    "d.created_at, d.updated_at, d.labelled_change";

Demonstration demo_from_row(const Query& q) {
  Demonstration d;
  d.id = q.int64(0);
  d.verb = q.text(1);
  d.source = parse_source(q.text(2)).value_or(Source::kTeacher);
  if (!q.is_null(3)) d.label = parse_label(q.text(3));
  d.binding = parse_binding(q.text(4));
  d.trace_format = q.text(5);
  d.steps = static_cast<std::int32_t>(q.int64(6));
  d.fluents = q.int64(7);
  if (!q.is_null(8)) d.scenario = q.text(8);
  d.created_at = q.text(9);
  d.updated_at = q.text(10);
  d.change = q.int64(11);
  return d;
}

// The stored label column as a Label (none when NULL).
std::optional<Label> label_of(const Query& q, int col) {
  if (q.is_null(col)) return std::nullopt;
  return parse_label(q.text(col));
}

}  // namespace

std::string_view source_name(Source s) { return s == Source::kTeacher ? "teacher" : "robot"; }
std::optional<Source> parse_source(std::string_view s) {
  if (s == "teacher") return Source::kTeacher;
  if (s == "robot") return Source::kRobot;
  return std::nullopt;
}

Result<std::int64_t> SqliteStore::bump_changes(SqliteDb& db, std::int64_t verb_id) {
  auto q = db.query("UPDATE verbs SET changes = changes + 1 WHERE id = ?1 RETURNING changes");
  q.bind(1, verb_id);
  if (!q.step()) {
    if (q.error()) return from_query(q, "counting the verb's change");
    return Error{ErrorCode::kNotFound, "no verb " + std::to_string(verb_id), "verb"};
  }
  const auto change = q.int64(0);
  q.run();  // finish the statement
  if (q.error()) return from_query(q, "counting the verb's change");
  bumped_.emplace_back(verb_id, change);
  return change;
}

Result<std::int64_t> SqliteStore::insert_demo(SqliteDb& db, const Verb& verb, const NewDemonstration& demo,
                                              std::int64_t change) {
  if (auto s = check_roles_of(verb.name, verb.roles, demo.binding); !s) return s.error();
  // Store the binding in the verb's role order.
  RoleBinding ordered;
  for (const auto& r : verb.roles)
    for (const auto& p : demo.binding)
      if (p.first == r) ordered.push_back(p);
  const auto now = now_rfc3339();
  auto q = db.query(
      "INSERT INTO demonstrations(verb_id, source, label, binding, trace_format, trace, relational, steps, "
      "fluents, scenario, created_at, updated_at, labelled_change) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?11, ?12)");
  q.bind(1, verb.id).bind(2, source_name(demo.source));
  if (demo.label) q.bind(3, label_name(*demo.label)); else q.bind_null(3);
  q.bind(4, binding_json(ordered)).bind(5, demo.trace_format).bind(6, demo.trace_json)
      .bind_blob(7, relational_to_blob(demo.relational)).bind(8, std::int64_t{demo.relational.length})
      .bind(9, static_cast<std::int64_t>(demo.relational.fluents.size())).bind_opt(10, demo.scenario).bind(11, now)
      .bind(12, in_training_set(demo.label) ? change : std::int64_t{0});
  if (!q.run()) return from_query(q, "storing demonstration");
  return db.last_insert_rowid();
}

Result<Demonstration> SqliteStore::add_demonstration(const std::string& verb, const NewDemonstration& demo,
                                                     const std::optional<IdempotencyKey>& idem) {
  auto added = add_demonstrations(verb, {demo}, idem);
  if (!added) return added.error();
  return get_demonstration(added->ids.front(), false);
}

Result<Added> SqliteStore::add_demonstrations(const std::string& verb, const std::vector<NewDemonstration>& demos,
                                              const std::optional<IdempotencyKey>& idem) {
  return write<Result<Added>>([&](SqliteDb& db) -> Result<Added> {
    auto v = verb_row(db, verb, false);
    if (!v) return v.error();
    Added out;
    out.change = v->changes;
    if (std::any_of(demos.begin(), demos.end(), [](const NewDemonstration& d) { return in_training_set(d.label); })) {
      auto change = bump_changes(db, v->id);  // once for the whole import
      if (!change) return change.error();
      out.change = *change;
    }
    for (const auto& d : demos) {
      auto id = insert_demo(db, *v, d, out.change);
      if (!id) return id.error();
      out.ids.push_back(*id);
    }
    if (idem) {
      auto c = claim_idempotency(db, *idem, demos.size() == 1 ? "demonstration" : "import", out.ids);
      if (!c) return c.error();
    }
    return out;
  });
}

Result<std::int64_t> SqliteStore::delete_demonstration(std::int64_t id) {
  return write<Result<std::int64_t>>([&](SqliteDb& db) -> Result<std::int64_t> {
    auto q = db.query("DELETE FROM demonstrations WHERE id = ?1 RETURNING verb_id, label");
    q.bind(1, id);
    if (!q.step()) {
      if (q.error()) return from_query(q, "deleting demonstration");
      return Error{ErrorCode::kNotFound, "no demonstration " + std::to_string(id), "id"};
    }
    const auto verb_id = q.int64(0);
    const auto was = label_of(q, 1);
    q.run();
    if (q.error()) return from_query(q, "deleting demonstration");
    exclusions_.forget(id);
    if (!in_training_set(was)) return std::int64_t{0};
    auto change = bump_changes(db, verb_id);
    if (!change) return change.error();
    auto r = db.query("INSERT INTO training_removals(verb_id, change, demonstration_id) VALUES (?1, ?2, ?3)");
    r.bind(1, verb_id).bind(2, *change).bind(3, id);
    if (!r.run()) return from_query(r, "recording the removal for training");
    return *change;
  });
}

Result<Demonstration> SqliteStore::set_label(std::int64_t id, std::optional<Label> label) {
  auto w = write<Status>([&](SqliteDb& db) -> Status {
    auto q = db.query("SELECT verb_id, label FROM demonstrations WHERE id = ?1");
    q.bind(1, id);
    if (!q.step()) {
      if (q.error()) return from_query(q, "reading demonstration");
      return Error{ErrorCode::kNotFound, "no demonstration " + std::to_string(id), "id"};
    }
    const auto verb_id = q.int64(0);
    const auto was = label_of(q, 1);
    // The training class: success, violation, or none (null and neither).
    const auto class_of = [](const std::optional<Label>& l) { return in_training_set(l) ? l : std::nullopt; };
    std::optional<std::int64_t> change;
    if (class_of(was) != class_of(label)) {
      auto c = bump_changes(db, verb_id);
      if (!c) return c.error();
      change = *c;
    }
    auto u = db.query(
        "UPDATE demonstrations SET label = ?2, updated_at = ?3, labelled_change = coalesce(?4, labelled_change) "
        "WHERE id = ?1");
    u.bind(1, id);
    if (label) u.bind(2, label_name(*label)); else u.bind_null(2);
    u.bind(3, now_rfc3339());
    if (change) u.bind(4, *change); else u.bind_null(4);
    if (!u.run()) return from_query(u, "relabelling demonstration");
    if (!in_training_set(label)) exclusions_.forget(id);  // it trains nothing now
    return Status::Ok();
  });
  if (!w) return w.error();
  return get_demonstration(id, false);
}

Result<Paged<Demonstration>> SqliteStore::list_demonstrations(const std::string& verb, const Page& page,
                                                              const DemonstrationFilter& filter) {
  VERBD_READER(r);
  auto v = verb_row(*r.get(), verb, false);  // its id only: no count
  if (!v) return v.error();
  // One fixed text per filter, each a plain conjunction of equalities, so
  // that SQLite walks the index of that filter (migration 8) in id order and
  // reads only the rows of the page; an OR of optional filters defeats every
  // index and reads each demonstration of the verb.
  std::string where = "d.verb_id = ?1 AND d.id > ?2";
  if (filter.unlabelled) where += " AND d.label IS NULL";
  else if (filter.label) where += " AND d.label = ?4";
  if (filter.source) where += " AND d.source = ?5";
  auto q = r->query(std::string("SELECT ") + kDemoColumns + " FROM demonstrations d JOIN verbs v ON v.id = d.verb_id WHERE " +
                    where + " ORDER BY d.id LIMIT ?3");
  q.bind(1, v->id).bind(2, page.after_id).bind(3, std::int64_t{page.size} + 1);
  if (filter.label && !filter.unlabelled) q.bind(4, std::string(label_name(*filter.label)));
  if (filter.source) q.bind(5, std::string(source_name(*filter.source)));
  std::vector<Demonstration> rows;
  while (q.step()) rows.push_back(demo_from_row(q));
  if (q.error()) return from_query(q, "listing demonstrations");
  return page_of(std::move(rows), page);
}

Result<Demonstration> SqliteStore::get_demonstration(std::int64_t id, bool with_trace) {
  VERBD_READER(r);
  auto q = r->query(std::string("SELECT ") + kDemoColumns +
                    ", d.trace, d.relational FROM demonstrations d JOIN verbs v ON v.id = d.verb_id WHERE d.id = ?1");
  q.bind(1, id);
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading demonstration");
    return Error{ErrorCode::kNotFound, "no demonstration " + std::to_string(id), "id"};
  }
  Demonstration d = demo_from_row(q);
  if (with_trace) {
    d.trace_json = q.text(12);
    auto rel = stored_relational(id, q.blob(13));
    if (!rel) return rel.error();
    d.relational = std::move(rel).value();
  }
  return d;
}

}  // namespace verbd::storage
