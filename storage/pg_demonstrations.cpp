// PgStore: demonstrations (the `demonstrations` table), with the same rules
// as SqliteStore's (storage/demonstrations.cpp): a write that changes which
// demonstrations are labelled success or violation bumps the verb's change
// counter (an UPDATE of the verb's row: concurrent bumps from any process
// wait for each other and never reach the same value) and stamps the
// demonstration with it; a deleted labelled one leaves a training_removals row.
#include <algorithm>

#include "storage/pg_store_internal.h"

namespace verbd::storage {

namespace {

constexpr const char* kDemoColumns =
    "d.id, v.name, d.source, d.label, d.binding, d.trace_format, d.steps, d.fluents, d.scenario, "
    "d.created_at, d.updated_at, d.labelled_change";

Demonstration demo_from_row(const PgRows& r, int i) {
  Demonstration d;
  d.id = r.int64(i, 0);
  d.verb = r.text(i, 1);
  d.source = parse_source(r.text(i, 2)).value_or(Source::kTeacher);
  if (!r.is_null(i, 3)) d.label = parse_label(r.text(i, 3));
  d.binding = parse_binding(r.text(i, 4));
  d.trace_format = r.text(i, 5);
  d.steps = static_cast<std::int32_t>(r.int64(i, 6));
  d.fluents = r.int64(i, 7);
  d.scenario = r.opt_text(i, 8);
  d.created_at = r.text(i, 9);
  d.updated_at = r.text(i, 10);
  d.change = r.int64(i, 11);
  return d;
}

std::optional<Label> label_of(const PgRows& r, int i, int col) {
  if (r.is_null(i, col)) return std::nullopt;
  return parse_label(r.text(i, col));
}

// A write whose verb went (deleted by another process mid-write) fails its
// foreign key: that is the verb not found, not an internal error.
Error verb_gone_or(const PgConn& c, const std::string& verb, Error e) {
  if (c.sqlstate() == kPgForeignKeyViolation) return Error{ErrorCode::kNotFound, "no verb named '" + verb + "'", "verb"};
  return e;
}

}  // namespace

Result<std::int64_t> PgStore::bump_changes(PgConn& c, WriteEffects& fx, std::int64_t verb_id) {
  // The NOTIFY goes out only if this transaction commits: other processes'
  // training listeners hear of the change (storage/pg_store.h).
  auto q = c.query(
      "WITH u AS (UPDATE verbs SET changes = changes + 1 WHERE id = $1 RETURNING changes) "
      "SELECT changes, pg_notify('verbd_changes', $2 || ' ' || $1 || ' ' || changes) FROM u",
      PgParams().add(verb_id).add(instance_));
  VERBD_PG_TRY(q);
  if (q->empty()) return Error{ErrorCode::kNotFound, "no verb " + std::to_string(verb_id), "verb"};
  const auto change = q->int64(0, 0);
  fx.bumped.emplace_back(verb_id, change);
  return change;
}

Result<std::vector<std::int64_t>> PgStore::insert_demos(PgConn& c, const Verb& verb,
                                                        const std::vector<const NewDemonstration*>& demos,
                                                        std::int64_t change) {
  const auto now = now_rfc3339();
  std::vector<PgParams> rows;
  rows.reserve(demos.size());
  for (const NewDemonstration* demo : demos) {
    if (auto s = check_roles_of(verb.name, verb.roles, demo->binding); !s) return s.error();
    RoleBinding ordered;  // the binding in the verb's role order
    for (const auto& r : verb.roles)
      for (const auto& p : demo->binding)
        if (p.first == r) ordered.push_back(p);
    PgParams& p = rows.emplace_back();
    p.add(verb.id).add(source_name(demo->source));
    if (demo->label) p.add(label_name(*demo->label));
    else p.add_null();
    p.add(binding_json(ordered)).add(demo->trace_format).add(demo->trace_json)
        .add_bytes(relational_to_blob(demo->relational));
    p.add(std::int64_t{demo->relational.length}).add(static_cast<std::int64_t>(demo->relational.fluents.size()));
    p.add_opt(demo->scenario).add(now).add(in_training_set(demo->label) ? change : std::int64_t{0});
  }
  // One round trip for the lot (an import of thousands).
  auto q = c.query_each(
      "INSERT INTO demonstrations(verb_id, source, label, binding, trace_format, trace, relational, steps, "
      "fluents, scenario, created_at, updated_at, labelled_change) "
      "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $11, $12) RETURNING id",
      rows);
  if (!q) return verb_gone_or(c, verb.name, q.error());
  std::vector<std::int64_t> ids;
  ids.reserve(q->size());
  for (const auto& r : *q) ids.push_back(r.int64(0, 0));
  return ids;
}

Result<Demonstration> PgStore::add_demonstration(const std::string& verb, const NewDemonstration& demo,
                                                 const std::optional<IdempotencyKey>& idem) {
  auto added = add_demonstrations(verb, {demo}, idem);
  if (!added) return added.error();
  return get_demonstration(added->ids.front(), false);
}

Result<Added> PgStore::add_demonstrations(const std::string& verb, const std::vector<NewDemonstration>& demos,
                                          const std::optional<IdempotencyKey>& idem) {
  return write<Result<Added>>([&](PgConn& c, WriteEffects& fx) -> Result<Added> {
    auto v = verb_row(c, verb, false);
    if (!v) return v.error();
    Added out;
    out.change = v->changes;
    if (std::any_of(demos.begin(), demos.end(), [](const NewDemonstration& d) { return in_training_set(d.label); })) {
      auto change = bump_changes(c, fx, v->id);  // once for the whole import
      if (!change) return change.error();
      out.change = *change;
    }
    std::vector<const NewDemonstration*> all;
    all.reserve(demos.size());
    for (const auto& d : demos) all.push_back(&d);
    auto ids = insert_demos(c, *v, all, out.change);
    if (!ids) return ids.error();
    out.ids = std::move(ids).value();
    if (idem) {
      auto cl = claim_idempotency(c, *idem, demos.size() == 1 ? "demonstration" : "import", out.ids);
      if (!cl) return cl.error();
    }
    return out;
  });
}

Result<std::int64_t> PgStore::delete_demonstration(std::int64_t id) {
  return write<Result<std::int64_t>>([&](PgConn& c, WriteEffects& fx) -> Result<std::int64_t> {
    auto q = c.query("DELETE FROM demonstrations WHERE id = $1 RETURNING verb_id, label", PgParams().add(id));
    VERBD_PG_TRY(q);
    if (q->empty()) return Error{ErrorCode::kNotFound, "no demonstration " + std::to_string(id), "id"};
    const auto verb_id = q->int64(0, 0);
    const auto was = label_of(*q, 0, 1);
    exclusions_.forget(id);
    if (!in_training_set(was)) return std::int64_t{0};
    auto change = bump_changes(c, fx, verb_id);
    if (!change) return change.error();
    auto r = c.query("INSERT INTO training_removals(verb_id, change, demonstration_id) VALUES ($1, $2, $3)",
                     PgParams().add(verb_id).add(*change).add(id));
    VERBD_PG_TRY(r);
    return *change;
  });
}

Result<Demonstration> PgStore::set_label(std::int64_t id, std::optional<Label> label) {
  auto w = write<Status>([&](PgConn& c, WriteEffects& fx) -> Status {
    // FOR UPDATE: two relabels of one demonstration (from any process) see
    // each other's label, so each bumps the counter only for a real move.
    auto q = c.query("SELECT verb_id, label FROM demonstrations WHERE id = $1 FOR UPDATE", PgParams().add(id));
    VERBD_PG_TRY(q);
    if (q->empty()) return Error{ErrorCode::kNotFound, "no demonstration " + std::to_string(id), "id"};
    const auto verb_id = q->int64(0, 0);
    const auto was = label_of(*q, 0, 1);
    const auto class_of = [](const std::optional<Label>& l) { return in_training_set(l) ? l : std::nullopt; };
    std::optional<std::int64_t> change;
    if (class_of(was) != class_of(label)) {
      auto ch = bump_changes(c, fx, verb_id);
      if (!ch) return ch.error();
      change = *ch;
    }
    PgParams p;
    p.add(id);
    if (label) p.add(label_name(*label));
    else p.add_null();
    p.add(now_rfc3339()).add_opt(change);
    auto u = c.query(
        "UPDATE demonstrations SET label = $2, updated_at = $3, labelled_change = coalesce($4::bigint, labelled_change) "
        "WHERE id = $1",
        p);
    VERBD_PG_TRY(u);
    if (!in_training_set(label)) exclusions_.forget(id);
    return Status::Ok();
  });
  if (!w) return w.error();
  return get_demonstration(id, false);
}

Result<Paged<Demonstration>> PgStore::list_demonstrations(const std::string& verb, const Page& page,
                                                          const DemonstrationFilter& filter) {
  return read<Result<Paged<Demonstration>>>([&](PgConn& c) -> Result<Paged<Demonstration>> {
    auto v = verb_row(c, verb, false);
    if (!v) return v.error();
    // One plain conjunction per filter, so that the planner walks that
    // filter's index in id order and reads only the rows of the page.
    PgParams p;
    p.add(v->id).add(page.after_id).add(std::int64_t{page.size} + 1);
    std::string where = "d.verb_id = $1 AND d.id > $2";
    if (filter.unlabelled) {
      where += " AND d.label IS NULL";
    } else if (filter.label) {
      p.add(label_name(*filter.label));
      where += " AND d.label = $" + std::to_string(p.size());
    }
    if (filter.source) {
      p.add(source_name(*filter.source));
      where += " AND d.source = $" + std::to_string(p.size());
    }
    auto q = c.query(std::string("SELECT ") + kDemoColumns + " FROM demonstrations d JOIN verbs v ON v.id = d.verb_id WHERE " +
                         where + " ORDER BY d.id LIMIT $3",
                     p);
    VERBD_PG_TRY(q);
    std::vector<Demonstration> rows;
    for (int i = 0; i < q->size(); ++i) rows.push_back(demo_from_row(*q, i));
    return page_of(std::move(rows), page);
  });
}

Result<Demonstration> PgStore::get_demonstration(std::int64_t id, bool with_trace) {
  return read<Result<Demonstration>>([&](PgConn& c) -> Result<Demonstration> {
    auto q = c.query(std::string("SELECT ") + kDemoColumns + (with_trace ? ", d.trace, d.relational" : "") +
                         " FROM demonstrations d JOIN verbs v ON v.id = d.verb_id WHERE d.id = $1",
                     PgParams().add(id));
    VERBD_PG_TRY(q);
    if (q->empty()) return Error{ErrorCode::kNotFound, "no demonstration " + std::to_string(id), "id"};
    Demonstration d = demo_from_row(*q, 0);
    if (with_trace) {
      d.trace_json = q->text(0, 12);
      auto rel = stored_relational(id, q->bytes(0, 13));
      if (!rel) return rel.error();
      d.relational = std::move(rel).value();
    }
    return d;
  });
}

}  // namespace verbd::storage
