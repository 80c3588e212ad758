// SqliteStore: learned models (tables `models`, `model_training`,
// `model_versions`) and the training reads and writes the trainer
// (server/jobs/trainer.h) makes: training_delta, training_backlog,
// verb_models, model_versions, write_models. The store builds no model
// itself.
#include <algorithm>
#include <iterator>
#include <set>

#include "storage/sqlite_store_internal.h"

namespace verbd::storage {

namespace {

// A read transaction on a pooled connection, so that what one call reads in
// several queries agrees; ended (COMMIT of nothing) when it goes.
class ReadTransaction {
 public:
  explicit ReadTransaction(SqliteDb& db) : db_(db), began_(db.exec("BEGIN", nullptr)) {}
  ReadTransaction(const ReadTransaction&) = delete;
  ReadTransaction& operator=(const ReadTransaction&) = delete;
  ~ReadTransaction() {
    if (began_) db_.exec("COMMIT", nullptr);
  }
  bool began() const { return began_; }

 private:
  SqliteDb& db_;
  bool began_;
};

#define VERBD_READ_TRANSACTION(name, db) \
  ReadTransaction name(db);              \
  if (!name.began()) return Error{ErrorCode::kUnavailable, (db).errmsg(), ""}


// The counters of verb `verb_id`, with its name.
struct VerbCounters {
  std::string name;
  std::int64_t changes = 0, trained_through = 0;
};
Result<VerbCounters> verb_counters(SqliteDb& db, std::int64_t verb_id) {
  auto q = db.query("SELECT name, changes, trained_through FROM verbs WHERE id = ?1");
  q.bind(1, verb_id);
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading verb");
    return Error{ErrorCode::kNotFound, "no verb " + std::to_string(verb_id), "verb"};
  }
  return VerbCounters{q.text(0), q.int64(1), q.int64(2)};
}

// The stored training set of the verb's model of `kind`, ascending.
Result<std::vector<std::int64_t>> training_set(SqliteDb& db, std::int64_t verb_id, const std::string& kind) {
  auto t = db.query("SELECT demonstration_id FROM model_training WHERE verb_id = ?1 AND kind = ?2 ORDER BY 1");
  t.bind(1, verb_id).bind(2, kind);
  std::vector<std::int64_t> ids;
  while (t.step()) ids.push_back(t.int64(0));
  if (t.error()) return from_query(t, "reading training set");
  return ids;
}

// The training set of the last version in the kind's history, replayed from
// its diffs (empty without history): what a model re-created after it was
// deleted is diffed against, so that replaying the history gives every
// version's set.
Result<std::vector<std::int64_t>> last_version_set(SqliteDb& db, std::int64_t verb_id, const std::string& kind) {
  auto q = db.query("SELECT added, removed FROM model_versions WHERE verb_id = ?1 AND kind = ?2 ORDER BY version");
  q.bind(1, verb_id).bind(2, kind);
  std::set<std::int64_t> set;
  while (q.step()) {
    for (auto id : parse_ids(q.text(1))) set.erase(id);
    for (auto id : parse_ids(q.text(0))) set.insert(id);
  }
  if (q.error()) return from_query(q, "reading the model's history");
  return std::vector<std::int64_t>(set.begin(), set.end());
}

std::vector<std::int64_t> minus(const std::vector<std::int64_t>& a, const std::vector<std::int64_t>& b) {
  std::vector<std::int64_t> out;
  std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

// Where the model of one kind stands: whether it exists, and the last
// version number of its history (which every new version raises). A build
// plans against it off the writer and writes only if it is still so.
struct ModelState {
  bool exists = false;
  std::int64_t last_version = 0;
  friend bool operator==(const ModelState&, const ModelState&) = default;
};
Result<ModelState> model_state(SqliteDb& db, std::int64_t verb_id, const std::string& kind) {
  auto q = db.query(
      "SELECT EXISTS (SELECT 1 FROM models WHERE verb_id = ?1 AND kind = ?2), "
      "(SELECT COALESCE(MAX(version), 0) FROM model_versions WHERE verb_id = ?1 AND kind = ?2)");
  q.bind(1, verb_id).bind(2, kind);
  if (!q.step()) return from_query(q, "reading model");
  return ModelState{q.int64(0) != 0, q.int64(1)};
}

// What write_models does for one kind, worked out from a read of the stored
// training set so that the write transaction only applies the difference.
struct ModelPlan {
  std::string kind;
  const std::string* body = nullptr;  // the update's (which outlives the plan); null: delete the model
  ModelState state;                        // as read
  bool unchanged = false;                  // the model exists with this training set: keep it
  std::vector<std::int64_t> want;          // the new training set, ascending
  std::vector<std::int64_t> added, removed;  // vs the previous version
};

Result<ModelPlan> plan_model(SqliteDb& db, std::int64_t verb_id, const ModelUpdate& update) {
  ModelPlan plan;
  plan.kind = model_kind_name(update.kind);
  plan.body = update.body ? &*update.body : nullptr;
  auto state = model_state(db, verb_id, plan.kind);
  if (!state) return state.error();
  plan.state = *state;
  if (!plan.body) return plan;
  plan.want = update.trained_on;
  std::sort(plan.want.begin(), plan.want.end());
  plan.want.erase(std::unique(plan.want.begin(), plan.want.end()), plan.want.end());
  auto have = plan.state.exists ? training_set(db, verb_id, plan.kind) : last_version_set(db, verb_id, plan.kind);
  if (!have) return have.error();
  // Unchanged training set: keep the version (training is deterministic).
  plan.unchanged = plan.state.exists && *have == plan.want;
  plan.added = minus(plan.want, *have);
  plan.removed = minus(*have, plan.want);
  return plan;
}

// Applies `plan` in the write transaction: O(its changes), not O(the set).
Status write_model(SqliteDb& db, std::int64_t verb_id, std::int64_t through, const ModelPlan& plan,
                   const std::string& now) {
  const std::string& kind = plan.kind;
  if (!plan.body) {
    if (!plan.state.exists) return Status::Ok();
    auto d = db.query("DELETE FROM models WHERE verb_id = ?1 AND kind = ?2");  // and, cascading, its training set
    d.bind(1, verb_id).bind(2, kind);
    if (!d.run()) return from_query(d, "deleting " + kind);
    return Status::Ok();
  }
  if (plan.unchanged) return Status::Ok();
  // The next version continues the history, also after the model was
  // deleted (every demonstration gone) and trained anew.
  auto q = db.query(
      "INSERT INTO models(verb_id, kind, version, body, updated_at) VALUES (?1, ?2, ?3, ?4, ?5) "
      "ON CONFLICT(verb_id, kind) DO UPDATE SET version = excluded.version, body = excluded.body, "
      "updated_at = excluded.updated_at");
  const std::int64_t version = plan.state.last_version + 1;
  q.bind(1, verb_id).bind(2, kind).bind(3, version).bind(4, *plan.body).bind(5, now);
  if (!q.run()) return from_query(q, "writing " + kind);
  // A re-created model starts with an empty training set.
  for (auto id : plan.state.exists ? plan.removed : std::vector<std::int64_t>{}) {
    auto del = db.query("DELETE FROM model_training WHERE verb_id = ?1 AND kind = ?2 AND demonstration_id = ?3");
    del.bind(1, verb_id).bind(2, kind).bind(3, id);
    if (!del.run()) return from_query(del, "updating training set");
  }
  for (auto id : plan.state.exists ? plan.added : plan.want) {
    auto ins = db.query("INSERT INTO model_training(verb_id, kind, demonstration_id) VALUES (?1, ?2, ?3)");
    ins.bind(1, verb_id).bind(2, kind).bind(3, id);
    if (!ins.run()) return from_query(ins, "updating training set");
  }
  auto hist = db.query(
      "INSERT INTO model_versions(verb_id, kind, version, added, removed, count, trained_through, created_at) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)");
  hist.bind(1, verb_id).bind(2, kind).bind(3, version).bind(4, ids_json(plan.added)).bind(5, ids_json(plan.removed))
      .bind(6, static_cast<std::int64_t>(plan.want.size())).bind(7, through).bind(8, now);
  if (!hist.run()) return from_query(hist, "recording the model's version");
  return Status::Ok();
}

}  // namespace

Result<std::vector<Store::Excluded>> SqliteStore::excluded_from_training(const std::string& verb) {
  std::int64_t verb_id = 0;
  {
    VERBD_READER(r);
    auto v = verb_row(*r.get(), verb, false);
    if (!v) return v.error();
    verb_id = v->id;
  }
  return exclusions_.of_verb(verb_id);
}

// ---------------------------------------------------------------- training

Result<TrainingDelta> SqliteStore::training_delta(std::int64_t verb_id, std::int64_t after) {
  VERBD_READER(r);
  SqliteDb& db = *r.get();
  VERBD_READ_TRANSACTION(tx, db);
  auto v = verb_counters(db, verb_id);
  if (!v) return v.error();
  TrainingDelta out;
  out.verb_id = verb_id;
  out.verb = v->name;
  out.through = v->changes;
  // Full also when the removals since `after` may have been consumed by a
  // later build, or `after` is not a counter of this verb (a verb deleted
  // and created again under the same id).
  out.full = after <= 0 || after < v->trained_through || after > v->changes;
  auto q = db.query(out.full ? "SELECT id, label, binding, relational FROM demonstrations "
                               "WHERE verb_id = ?1 AND label IN ('success', 'violation') ORDER BY id"
                             : "SELECT id, label, binding, relational FROM demonstrations "
                               "WHERE verb_id = ?1 AND labelled_change > ?2 ORDER BY id");
  q.bind(1, verb_id);
  if (!out.full) q.bind(2, after);
  while (q.step()) {
    TrainingDemo d;
    d.id = q.int64(0);
    if (!q.is_null(1)) d.label = parse_label(q.text(1));
    if (!in_training_set(d.label)) {
      exclusions_.forget(d.id);
      out.changed.push_back(std::move(d));
      continue;
    }
    auto t = exclusions_.trainable(v->name, verb_id, d.id, q.blob(3), q.text(2));
    if (!t) return t.error();
    d.excluded = std::move(t->excluded);
    d.lifted = std::move(t->lifted);
    out.changed.push_back(std::move(d));
  }
  if (q.error()) return from_query(q, "reading training demonstrations");
  if (!out.full) {
    auto rm = db.query(
        "SELECT DISTINCT demonstration_id FROM training_removals WHERE verb_id = ?1 AND change > ?2 ORDER BY 1");
    rm.bind(1, verb_id).bind(2, after);
    while (rm.step()) out.removed.push_back(rm.int64(0));
    if (rm.error()) return from_query(rm, "reading training removals");
  }
  return out;
}

Result<std::vector<TrainingBacklog>> SqliteStore::training_backlog(bool every_labelled) {
  VERBD_READER(r);
  auto q = r->query(
      "SELECT id, changes, trained_through FROM verbs v WHERE changes > trained_through OR (?1 AND EXISTS "
      "(SELECT 1 FROM demonstrations d WHERE d.verb_id = v.id AND d.label IN ('success', 'violation'))) "
      "ORDER BY id");
  q.bind(1, std::int64_t{every_labelled ? 1 : 0});
  std::vector<TrainingBacklog> out;
  while (q.step()) out.push_back({q.int64(0), q.int64(1), q.int64(2)});
  if (q.error()) return from_query(q, "reading the training backlog");
  return out;
}

Result<std::vector<Model>> SqliteStore::verb_models(std::int64_t verb_id) {
  VERBD_READER(r);
  SqliteDb& db = *r.get();
  VERBD_READ_TRANSACTION(tx, db);
  auto v = verb_counters(db, verb_id);
  if (!v) return v.error();
  auto q = db.query("SELECT kind, version, body, updated_at FROM models WHERE verb_id = ?1 ORDER BY kind");
  q.bind(1, verb_id);
  std::vector<Model> out;
  while (q.step()) {
    auto kind = parse_model_kind(q.text(0));
    if (!kind) continue;  // a kind this code does not know
    auto ids = training_set(db, verb_id, q.text(0));
    if (!ids) return ids.error();
    out.push_back({v->name, *kind, q.int64(1), q.text(2), std::move(ids).value(), q.text(3), v->trained_through});
  }
  if (q.error()) return from_query(q, "reading models");
  return out;
}

Result<std::map<ModelKind, std::int64_t>> SqliteStore::model_versions(std::int64_t verb_id) {
  VERBD_READER(r);
  SqliteDb& db = *r.get();
  auto q = db.query("SELECT kind, version FROM models WHERE verb_id = ?1");
  q.bind(1, verb_id);
  std::map<ModelKind, std::int64_t> out;
  while (q.step()) {
    if (auto kind = parse_model_kind(q.text(0))) out[*kind] = q.int64(1);  // a kind this code does not know: skipped
  }
  if (q.error()) return from_query(q, "reading model versions");
  return out;
}

Result<std::vector<Model>> SqliteStore::write_models(std::int64_t verb_id, std::int64_t through,
                                                     const std::vector<ModelUpdate>& updates) {
  // The stored training sets are read and diffed here, on the caller's
  // thread; the writer only checks that no model changed since and applies
  // the differences, so that a large verb's build does not hold up uploads.
  std::vector<ModelPlan> plans;
  {
    VERBD_READER(r);
    SqliteDb& db = *r.get();
    VERBD_READ_TRANSACTION(tx, db);
    for (const auto& u : updates) {
      auto plan = plan_model(db, verb_id, u);
      if (!plan) return plan.error();
      plans.push_back(std::move(plan).value());
    }
  }
  return write<Result<std::vector<Model>>>([&](SqliteDb& db) -> Result<std::vector<Model>> {
    auto v = verb_counters(db, verb_id);
    if (!v) return v.error();
    // Equal to the stored trained_through: the same change built again (a
    // warm-up that finds the stored models out of date, e.g. the work limits
    // changed since): allowed, it changes what the models are, not what they
    // include.
    if (through < v->trained_through || through > v->changes) {
      return Error{ErrorCode::kConflict,
                   "a stale build of verb '" + v->name + "': it read change " + std::to_string(through) +
                       ", the stored models include change " + std::to_string(v->trained_through) + " of " +
                       std::to_string(v->changes),
                   "through"};
    }
    const std::string now = now_rfc3339();
    for (const auto& plan : plans) {
      auto state = model_state(db, verb_id, plan.kind);
      if (!state) return state.error();
      if (!(*state == plan.state)) {
        return Error{ErrorCode::kConflict,
                     "the " + plan.kind + " of verb '" + v->name + "' changed while this build was written",
                     "through"};
      }
      if (auto w = write_model(db, verb_id, through, plan, now); !w) return w.error();
    }
    auto t = db.query("UPDATE verbs SET trained_through = ?2 WHERE id = ?1");
    t.bind(1, verb_id).bind(2, through);
    if (!t.run()) return from_query(t, "recording what the models include");
    auto rm = db.query("DELETE FROM training_removals WHERE verb_id = ?1 AND change <= ?2");
    rm.bind(1, verb_id).bind(2, through);
    if (!rm.run()) return from_query(rm, "consuming training removals");
    const bool wrote = std::any_of(plans.begin(), plans.end(), [](const ModelPlan& p) {
      return p.body ? !p.unchanged : p.state.exists;
    });
    if (wrote || through > v->trained_through) models_changed_ = true;
    // Without the bodies: the caller has them, and a long signature's is
    // hundreds of megabytes.
    auto q = db.query("SELECT kind, version, '', updated_at FROM models WHERE verb_id = ?1 ORDER BY kind");
    q.bind(1, verb_id);
    std::vector<Model> out;
    while (q.step()) {
      if (auto kind = parse_model_kind(q.text(0))) {
        out.push_back({v->name, *kind, q.int64(1), q.text(2), {}, q.text(3), through});
      }
    }
    if (q.error()) return from_query(q, "reading models");
    return out;
  });
}

// ---------------------------------------------------------------- reads

Result<Model> SqliteStore::get_model(const std::string& verb, ModelKind model_kind) {
  const std::string kind = model_kind_name(model_kind);
  VERBD_READER(r);
  SqliteDb& db = *r.get();
  // One read transaction so that the body and its training set agree.
  VERBD_READ_TRANSACTION(tx, db);
  auto v = verb_row(db, verb, false);
  if (!v) return v.error();
  auto q = db.query("SELECT version, body, updated_at FROM models WHERE verb_id = ?1 AND kind = ?2");
  q.bind(1, v->id).bind(2, kind);
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading model");
    return Error{ErrorCode::kNotFound,
                 "verb '" + verb + "' has no " + kind + " yet: upload a demonstration labelled success", "kind"};
  }
  auto ids = training_set(db, v->id, kind);
  if (!ids) return ids.error();
  return Model{verb, model_kind, q.int64(0), q.text(1), std::move(ids).value(), q.text(2), v->trained_through};
}

Result<Paged<ModelVersion>> SqliteStore::list_model_versions(const std::string& verb, ModelKind kind,
                                                             const Page& page) {
  VERBD_READER(r);
  auto v = verb_row(*r.get(), verb, false);
  if (!v) return v.error();
  auto q = r->query(
      "SELECT version, added, removed, count, trained_through, created_at FROM model_versions "
      "WHERE verb_id = ?1 AND kind = ?2 AND version > ?3 ORDER BY version LIMIT ?4");
  q.bind(1, v->id).bind(2, model_kind_name(kind)).bind(3, page.after_id).bind(4, std::int64_t{page.size} + 1);
  std::vector<ModelVersion> out;
  while (q.step()) {
    out.push_back(ModelVersion{q.int64(0), parse_ids(q.text(1)), parse_ids(q.text(2)), q.int64(3), q.int64(4),
                               q.text(5)});
  }
  if (q.error()) return from_query(q, "listing model versions");
  return page_of(std::move(out), page, [](const ModelVersion& m) { return m.version; });
}

Result<std::vector<Model>> SqliteStore::list_models(ModelKind kind) {
  VERBD_READER(r);
  auto q = r->query(
      "SELECT v.name, m.version, m.body, m.updated_at, v.trained_through FROM models m "
      "JOIN verbs v ON v.id = m.verb_id WHERE m.kind = ?1 ORDER BY v.name");
  q.bind(1, model_kind_name(kind));
  std::vector<Model> out;
  while (q.step()) out.push_back({q.text(0), kind, q.int64(1), q.text(2), {}, q.text(3), q.int64(4)});
  if (q.error()) return from_query(q, "listing models");
  return out;
}

Result<std::vector<std::pair<std::int64_t, RelationalTrace>>> SqliteStore::training_traces(const std::string& verb) {
  VERBD_READER(r);
  auto v = verb_row(*r.get(), verb, false);
  if (!v) return v.error();
  auto q = r->query(
      "SELECT id, binding, relational FROM demonstrations WHERE verb_id = ?1 AND label = 'success' ORDER BY id");
  q.bind(1, v->id);
  std::vector<std::pair<std::int64_t, RelationalTrace>> out;
  while (q.step()) {
    auto t = exclusions_.trainable(verb, v->id, q.int64(0), q.blob(2), q.text(1));
    if (!t) return t.error();
    if (!t->excluded) out.emplace_back(q.int64(0), std::move(t->lifted));
  }
  if (q.error()) return from_query(q, "reading training traces");
  return out;
}

}  // namespace verbd::storage
